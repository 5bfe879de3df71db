"""``make reproduce`` is a build of file targets: what a change remakes, and what it leaves alone.

The Makefile is run here in a copy of the checkout's inputs (the Makefile, configs, datasets, the package's
sources) with ``make -t``: every result out of date is touched, not computed, and named on stdout. So no
result is computed and the checkout's own venv is never touched: the copy's venv is a ``bin/python`` that
runs this interpreter.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="GNU make is not installed")


def _make(tree: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ["make", "-C", str(tree), "--no-print-directory", "VENV=venv", "OUT=out", *args],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def _remade(tree: Path, *args: str) -> set[str]:
    """The results that ``make reproduce`` would remake: ``make -t`` touches them and prints each one."""
    res = _make(tree, "-t", "reproduce", *args)
    assert res.returncode == 0, res.stderr
    return {Path(n).name for n in re.findall(r"^touch (out/\S+)$", res.stdout, re.M)}


@pytest.fixture
def tree(tmp_path: Path) -> Path:
    """A copy of the inputs of ``make reproduce``, every result already made (``make -t``)."""
    t = tmp_path / "checkout"
    t.mkdir()
    for name in ("Makefile", "pyproject.toml", "setup.py", "README.md"):
        shutil.copy2(ROOT / name, t / name)
    ignore = shutil.ignore_patterns("__pycache__", "*.so", "*.egg-info")
    for d in ("configs", "datasets", "docs", "orthosis_cli"):
        shutil.copytree(ROOT / d, t / d, ignore=ignore)
    venv = t / "venv" / "bin"
    venv.mkdir(parents=True)
    (venv / "python").write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')
    (venv / "python").chmod(0o755)
    (t / "venv" / ".installed").touch()
    res = _make(t, "-t", "reproduce")
    assert res.returncode == 0, res.stderr
    return t


def test_a_second_make_reproduce_remakes_nothing(tree: Path) -> None:
    assert _remade(tree) == set()
    # -q: exit 1 when something would be remade; the phony goal itself always "would", so ask for the report
    res = _make(tree, "-q", "out/REPORT.md")
    assert res.returncode == 0, res.stdout


def test_touching_the_lqr_config_remakes_the_lqr_results_and_the_report_only(tree: Path) -> None:
    os.utime(tree / "configs" / "paper" / "lqr.yaml")
    remade = _remade(tree)
    # (make -t names one file of a step that writes several: its .json)
    assert {
        "REPORT.md",
        "paper_lqr.yaml",
        "viability_lqr.json",
        "sim_lqr.json",
        "rig_lqr.json",
        "analyze_lqr.json",
    } <= remade
    assert {"cmp_paper_lqr_grid.json", "rob_paper_lqr.json", "sav_cmp_paper_lqr.json", "zmp_base_lqr.json"} <= remade
    assert {"var_foot_paper_lqr_rob.json", "rig_sect5_lqr_friction.json", "sect5_scan_lqr_x4.json"} <= remade
    # nothing of another controller, and no design, savable map, synthesis or identification
    others = {n for n in remade if "lqr" not in n} - {"REPORT.md", ".docs-checked"}
    assert others == set()
    assert not any(n.startswith(("design_", "synth_", "savable", "library")) for n in remade)


def test_a_design_config_remakes_that_design_and_what_compares_it(tree: Path) -> None:
    os.utime(tree / "configs" / "paper" / "design_mbc.yaml")
    remade = _remade(tree)
    assert {"design_mbc.json", "cmp_design_mbc_grid.json", "rob_design_mbc.json", "sav_cmp_design_mbc.json"} <= remade
    assert {n for n in remade if "design_mbc" not in n} == {"REPORT.md", ".docs-checked"}


def test_a_change_to_the_code_remakes_every_result(tree: Path) -> None:
    os.utime(tree / "orthosis_cli" / "sim" / "__init__.py")
    remade = _remade(tree)
    assert {"model.h5", "synth_mbc.json", "savable.json", "library.json", "ankle.h5", "REPORT.md"} <= remade
    assert len(remade) > 120


def test_a_finer_setting_remakes_only_the_steps_it_changes(tree: Path) -> None:
    remade = _remade(tree, "SAVABLE=fine")
    assert {"savable.json", "library.json", "sav_cmp_paper_mbc.json", "cmp_plan_track_grid.json", "REPORT.md"} <= remade
    assert not any(n.startswith(("design_", "synth_", "viability_", "zmp_", "rob_paper")) for n in remade)
    assert _remade(tree, "SAVABLE=fine") == set()
    # and back: the stamp holds the value, so the coarse results are made again, not the fine ones reused
    assert {"savable.json", "sav_cmp_paper_mbc.json"} <= _remade(tree)


def test_dask_sends_the_maps_designs_robustness_savable_and_the_library_to_the_scheduler(tree: Path) -> None:
    os.utime(tree / "orthosis_cli" / "sim" / "__init__.py")
    res = _make(tree, "-n", "reproduce", "DASK=tcp://127.0.0.1:8786")
    assert res.returncode == 0, res.stderr
    lines = res.stdout.replace("\\\n", " ").splitlines()
    for verb in (" viability ", " robustness ", " savable ", "--objective viability", " plan --model"):
        batch = [line for line in lines if verb in line]
        assert batch and all("--dask tcp://127.0.0.1:8786" in line for line in batch), verb
    # and nothing else: the rig, the simulations and the report run here
    assert not any("--dask" in line for line in lines if " run-rig " in line or " simulate " in line)


def test_every_result_the_report_reads_by_the_manifest_is_a_target(tree: Path) -> None:
    from orthosis_cli.report import manifest

    m = manifest.load()
    out = tree / "out"
    wanted = []
    for name, _ in m.compared_rows():
        wanted += [m.path(out, r, ".json", name=name) for r in ("grid", "held", "sim", "analyze", "robustness")]
        wanted.append(m.path(out, "savable_grid", ".json", name=name))
    for name, _ in m.variant_rows():
        for plant in ("foot", "nofoot"):
            wanted += [m.path(out, r, ".json", plant=plant, name=name) for r in ("variant_sim", "variant_grid")]
            wanted.append(m.path(out, "variant_analyze", ".json", plant=plant, name=name))
        wanted.append(m.path(out, "variant_robustness", ".json", plant="foot", name=name))
    wanted += [m.path(out, "variant_rig", ".json", name=n) for n in ("paper_mbc", "mbc_integral")]
    for h in m.hypotheses():
        wanted += [m.path(out, "zmp_map", ".json", hypothesis=h, controller=c) for c in ("mbc", "lqr")]
    assert len(wanted) > 90
    # make -t made (touched) every target of make reproduce, so a name the Makefile does not make is missing
    assert [p.name for p in wanted if not p.is_file()] == []


def test_a_manifest_file_name_without_its_fields_is_refused() -> None:
    from orthosis_cli.config import from_mapping, read_yaml
    from orthosis_cli.errors import ConfigError
    from orthosis_cli.report import manifest

    data = read_yaml(ROOT / "configs" / "paper" / "reproduce.yaml")
    data["files"]["variant_sim"] = "var_{name}_sim"
    with pytest.raises(ConfigError, match=r"files\.variant_sim.*\{plant\}"):
        from_mapping(manifest.Manifest, data, "reproduce.yaml")
