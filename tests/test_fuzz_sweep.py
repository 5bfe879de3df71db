"""Every number of every shipped config, one at a time, set to the values a fuzzer finds first.

The hypothesis fuzz (``test_fuzz_readers.py``) draws mutations at random and combines them, so each
``make fuzz`` run found a few new single keys that reached the numerics (a gain limit of 1e308, gravity
1e308, a count past int64).  This sweep tries them all, deterministically: every numeric leaf of every
YAML reader's file set to 1e308, -1e308, 5e-324 and 0 (an integer to 10**30, -1 and 0), through the
command that reads it.  Each must end cleanly (:func:`fuzz_support.verdict`); the failures are listed
together.  It runs under ``make fuzz`` only: about 2,200 commands, too many for ``make test``.
"""

from __future__ import annotations

import copy
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml
from fuzz_support import FACTOR, PAPER, describe, load_base, small_limits, tally, time_limit, verdict
from test_fuzz_readers import (
    DATA,
    IDENT,
    INPUTS,
    NO_OUTPUT,
    TINY_DESIGN,
    YAML_OUTPUT,
    YAML_READERS,
    _value,
    runner,
)

from orthosis_cli.cli.app import app

Build = Callable[[Path, Path, Path], list[str]]
FLOATS = [1e308, -1e308, 5e-324, 0.0]
INTS = [10**30, -1, 0]


def _design(name: str) -> tuple[Path, dict[str, Any], Build, list[Path]]:
    changes = {k.replace(".", "__"): _value(v) for k, v in (kv.split("=", 1) for kv in TINY_DESIGN)}
    base = load_base(PAPER / name, **changes)
    start = base.get("start", {})
    for key in ("controller", "synthesis"):
        if isinstance(start.get(key), str):
            start[key] = str(PAPER / start[key])
    kind = "mbc" if "mbc" in name else "linear"

    def build(f: Path, d: Path, out: Path) -> list[str]:
        args = ["synthesize", "--model", str(PAPER / "model.yaml"), "--type", kind, "--objective", "viability"]
        return [*args, "--config", str(f), "--out", str(out)]

    return PAPER / name, base, build, []


def _synthesis() -> tuple[Path, dict[str, Any], Build, list[Path]]:
    def build(f: Path, d: Path, out: Path) -> list[str]:
        args = ["synthesize", "--model", str(PAPER / "model.yaml"), "--type", "mbc", "--config", str(f)]
        return [*args, "--workers", "1", "--out", str(out)]

    src = PAPER / "synthesize_mbc.yaml"
    return src, load_base(src, starts=1, sampling_budget=2000), build, []


def _thigh_torso() -> tuple[Path, dict[str, Any], Build, list[Path]]:
    data = DATA / "thigh_torso_excitation.h5"

    def build(f: Path, d: Path, out: Path) -> list[str]:
        return ["identify-thigh-torso", "--data", str(data), "--config", str(f), "--out", str(out)]

    return IDENT / "thigh_torso.yaml", load_base(IDENT / "thigh_torso.yaml"), build, [data]


def _readers() -> dict[str, tuple[Path, dict[str, Any], Build, list[Path]]]:
    out = {r: (src, load_base(src, **ch), b, INPUTS.get(r, [])) for r, (src, ch, b, _) in YAML_READERS.items()}
    out["synthesize_mbc.yaml (synthesize)"] = _synthesis()
    out["design_mbc.yaml (synthesize --objective viability)"] = _design("design_mbc.yaml")
    out["design_lqr.yaml (synthesize --objective viability)"] = _design("design_lqr.yaml")
    out["identify thigh_torso.yaml (identify-thigh-torso)"] = _thigh_torso()
    return out


READERS = _readers()


def leaves(node: Any, path: tuple[Any, ...] = ()) -> Iterator[tuple[tuple[Any, ...], int | float]]:
    """Every number in a parsed YAML tree, with its path of keys and list indices."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from leaves(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from leaves(v, (*path, i))
    elif isinstance(node, (int, float)) and not isinstance(node, bool):
        yield path, node


def _set(tree: Any, path: tuple[Any, ...], value: Any) -> Any:
    new = copy.deepcopy(tree)
    node = new
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    return new


@pytest.fixture(scope="module", autouse=True)
def _small_limits() -> Iterator[None]:
    with small_limits():
        yield


def test_the_sweep_covers_every_number_of_the_readers_files() -> None:
    """The leaves found are the numbers in the file (a walk that missed lists would sweep nothing there)."""
    tree = {"a": 1, "b": [2.0, {"c": 3}], "d": True, "e": "x", "f": None}
    assert list(leaves(tree)) == [(("a",), 1), (("b", 0), 2.0), (("b", 1, "c"), 3)]
    assert sum(1 for r in READERS.values() for _ in leaves(r[1])) > 500


@pytest.mark.slow
@pytest.mark.skipif(FACTOR == 1, reason="about 2,200 commands: make fuzz runs the sweep (ORTHOSIS_FUZZ > 1)")
# one example per reader under make fuzz (pytest-xdist shares them out); one skipped test under make test
@pytest.mark.parametrize("reader", list(READERS) if FACTOR > 1 else ["every reader"])
def test_every_number_of_a_config_set_to_an_extreme_ends_in_a_clean_exit(
    reader: str, tmp_path_factory: pytest.TempPathFactory
) -> None:
    src, base, build, inputs = READERS[reader]
    scratch = tmp_path_factory.mktemp("sweep")
    problems = []
    for path, value in leaves(base):
        for extreme in INTS if isinstance(value, int) else FLOATS:
            d = Path(tempfile.mkdtemp(dir=scratch))
            f = d / src.name
            f.write_text(yaml.safe_dump(_set(base, path, extreme), sort_keys=False))
            out = d / ("out.yaml" if reader in YAML_OUTPUT else "out.h5")
            args = build(f, scratch, out)
            with time_limit(example=describe(args, f)):
                res = runner.invoke(app, args)
            problem = verdict(res, [f, *inputs], None if reader in NO_OUTPUT else out)
            tally(f"sweep {reader}", problem)
            if problem is not None:
                problems.append(f"{'.'.join(map(str, path))}={extreme!r}: {problem}")
            shutil.rmtree(d)
    assert not problems, f"{reader}: {len(problems)} not clean:\n" + "\n".join(problems)
