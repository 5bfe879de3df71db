"""The ZMP hypotheses of Sect. 4.2: each is a viability option that is off by default, and each acts."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from orthosis_cli.config import apply_overrides, from_mapping, load, to_mapping
from orthosis_cli.control.controllers import load_controller
from orthosis_cli.jobs.zmp_hypotheses import HYPOTHESES
from orthosis_cli.model import Model
from orthosis_cli.sim.viability import ViabilityConfig, compute_cells

ROOT = Path(__file__).resolve().parent.parent


def test_the_makefile_runs_the_hypotheses_the_report_lists() -> None:
    text = (ROOT / "Makefile").read_text()
    names = re.search(r"^ZMP_HYP := (.*)$", text, re.M)
    assert names is not None and names.group(1).split() == list(HYPOTHESES)
    for name, (_, sets) in HYPOTHESES.items():
        m = re.search(rf"^ZMP_SETS_{name} :=(.*)$", text, re.M)
        assert m is not None, name
        assert m.group(1).split() == [w for s in sets.split() for w in ("--set", s)], name


def test_no_hypothesis_is_a_default(paper_dir: Path) -> None:
    cfg = load(ViabilityConfig, paper_dir / "viability.yaml")
    assert not cfg.judging.stop_at_first_failure
    assert cfg.judging.zmp_supported_mass_kg is None and cfg.judging.zmp_min_vertical_force_n is None
    assert not cfg.plant.knee_stop.enabled


@pytest.mark.parametrize(
    ("sets", "effect"),
    [
        # an unreachable threshold on the vertical reaction leaves no ZMP exit
        (["judging.zmp_min_vertical_force_n=1000"], "no_zmp"),
        # more carried mass: never more exits than the pendulum's own
        (["judging.zmp_supported_mass_kg=40"], "fewer_zmp"),
        # stopping at the first failure: a cell is never both failures unless they start at the same step
        (["judging.stop_at_first_failure=true"], "fewer_both"),
    ],
)
def test_each_judging_option_acts_on_the_map(model: Model, paper_dir: Path, sets: list[str], effect: str) -> None:
    base = ViabilityConfig(duration_s=2.0)
    K, H = np.meshgrid(np.linspace(-30, 0, 4), np.linspace(-20, 60, 5))
    ctl = load_controller(paper_dir / "lqr.yaml", model)
    ref = compute_cells(model, ctl, base, K.ravel(), H.ravel())["outcome"]
    cfg = from_mapping(ViabilityConfig, apply_overrides(to_mapping(base), sets, "test"))
    mass = cfg.judging.zmp_supported_mass_kg
    if mass is not None:  # as the viability job applies it: the model's carried mass
        from orthosis_cli.api import load_model

        model = load_model(paper_dir / "model.yaml", [f"assumptions.supported_mass_kg={mass}"])
        ctl = load_controller(paper_dir / "lqr.yaml", model)
    got = compute_cells(model, ctl, cfg, K.ravel(), H.ravel())["outcome"]
    zmp = lambda o: np.isin(o, (2, 3)).sum()  # noqa: E731
    assert zmp(ref) > 0
    if effect == "no_zmp":
        assert zmp(got) == 0
    elif effect == "fewer_zmp":
        assert zmp(got) < zmp(ref)
    else:
        assert (got == 3).sum() < max((ref == 3).sum(), 1)
