"""Config loading shared by ``run-rig`` and ``rig-serve``: ``--set truth.KEY=V`` goes to the truth file."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from orthosis_cli.config import load
from orthosis_cli.errors import ConfigError
from orthosis_cli.rig.config import RigConfig, Truth

TRUTH_PREFIX = "truth."


def load_rig_configs(
    config: Path | None, truth: Path | None, sets: Sequence[str], seed: int | None
) -> tuple[RigConfig, Truth]:
    rig_sets = [s for s in sets if not s.startswith(TRUTH_PREFIX)]
    truth_sets = [s[len(TRUTH_PREFIX) :] for s in sets if s.startswith(TRUTH_PREFIX)]
    cfg = load(RigConfig, config, rig_sets)
    tr = load(Truth, truth, truth_sets, ignore=("kind", "schema_version"), shown_prefix=TRUTH_PREFIX)
    if seed is not None:
        cfg = replace(cfg, seed=seed)
    return cfg, tr


def check_choice(option: str, value: str, choices: Sequence[str]) -> None:
    if value not in choices:
        raise ConfigError(f"{option} {value!r}: expected one of: {', '.join(choices)}")
