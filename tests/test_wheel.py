"""The tool as a user installs it: a wheel in a fresh virtual environment, run outside any checkout."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from orthosis_cli.resources import SHIPPED

ROOT = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.slow


def _run(cmd: list[str], cwd: Path, timeout: float = 900) -> subprocess.CompletedProcess[str]:
    res = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert res.returncode == 0, f"{' '.join(cmd)}\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}"
    return res


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(the fresh environment's bin folder, a working folder outside the repository)."""
    tmp = tmp_path_factory.mktemp("wheel")
    build = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-v", "-w", str(tmp / "dist"), str(ROOT)], tmp)
    # the licence as an SPDX expression: setuptools warns of nothing deprecated
    assert "Deprecat" not in build.stdout + build.stderr, build.stdout[-3000:]
    wheels = list((tmp / "dist").glob("orthosis_cli-*.whl"))
    assert len(wheels) == 1
    _run([sys.executable, "-m", "venv", str(tmp / "venv")], tmp)
    bin_ = tmp / "venv" / "bin"
    _run([str(bin_ / "python"), "-m", "pip", "install", "--quiet", str(wheels[0])], tmp)
    work = tmp / "elsewhere"
    work.mkdir()
    return bin_, work


def test_the_wheel_carries_the_shipped_configs_and_datasets_byte_for_byte(installed: tuple[Path, Path]) -> None:
    bin_, work = installed
    res = _run([str(bin_ / "python"), "-c", "from orthosis_cli.resources import data_root; print(data_root())"], work)
    data = Path(res.stdout.strip())
    assert data.name == "data" and ROOT not in data.parents
    for d in SHIPPED:
        src = sorted(p.relative_to(ROOT) for p in (ROOT / d).rglob("*") if p.is_file())
        got = sorted(p.relative_to(data) for p in (data / d).rglob("*") if p.is_file())
        assert got == src
        for rel in src:
            assert (data / rel).read_bytes() == (ROOT / rel).read_bytes(), rel
    licence = list((bin_.parent / "lib").glob("python3*/site-packages/orthosis_cli-*.dist-info/licenses/LICENSE"))
    assert len(licence) == 1


def test_the_installed_tool_runs_the_readme_examples_by_their_packaged_names(
    installed: tuple[Path, Path], tmp_path: Path
) -> None:
    bin_, work = installed
    exe = str(bin_ / "orthosis")
    assert _run([exe, "--version"], work).stdout.startswith("orthosis-cli ")
    sim = ["simulate", "--model", "paper:model", "--controller", "paper:mbc", "--config", "paper:simulate", "--json"]
    a = json.loads(_run([exe, *sim, "--out", "sim.h5"], work).stdout)
    # the same numbers as from the checkout
    here = str(Path(sys.executable).with_name("orthosis"))
    b = json.loads(_run([here, *sim, "--out", str(tmp_path / "s.h5")], ROOT).stdout)
    assert a == b
    grid = ["--set", "grid.knee_points=3", "--set", "grid.hip_points=3", "--out", "map.h5", "--json"]
    via = ["viability", "--model", "paper:model", "--controller", "paper:lqr", "--config", "paper:viability", *grid]
    v = json.loads(_run([exe, *via], work).stdout)
    assert abs(sum(v["fractions"].values()) - 1.0) < 1e-9 and (work / "map.h5").exists()
    rig = ["run-rig", "--model", "paper:model", "--controller", "paper:mbc", "-e", "crouch-to-stand"]
    rig += ["--truth", "rig:truth", "--set", "experiments.crouch_to_stand.duration_s=0.5", "--out", "rig.h5", "--json"]
    r = json.loads(_run([exe, *rig], work).stdout)
    assert r["transport"] == "virtual" and r["host"]["periods"] > 200
    _run([exe, "examples", "mine"], work)
    mine = work / "mine" / "configs" / "paper" / "mbc.yaml"
    assert mine.read_bytes() == (ROOT / "configs" / "paper" / "mbc.yaml").read_bytes()
