"""Requests too big to run are refused before any work, with their size and the way to raise the limit."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from orthosis_cli import limits
from orthosis_cli.cli.app import app
from orthosis_cli.config import FieldError, from_mapping
from orthosis_cli.control.synthesis import PolePlacementConfig
from orthosis_cli.errors import ConfigError
from orthosis_cli.rig.config import RigConfig
from orthosis_cli.sim.robustness import RobustnessConfig
from orthosis_cli.sim.simulate import IntegratorSettings, SimulateConfig
from orthosis_cli.sim.viability import GridConfig, ViabilityConfig

runner = CliRunner()


def _run(*args: str) -> object:
    start = time.perf_counter()
    res = runner.invoke(app, list(args))
    res.elapsed = time.perf_counter() - start  # type: ignore[attr-defined]
    return res


def _refusal(res: object, env: str) -> str:
    assert res.exit_code == 2, res.output  # type: ignore[attr-defined]
    err = res.stderr.strip().splitlines()  # type: ignore[attr-defined]
    assert len(err) == 1 and err[0].startswith("error: "), res.stderr  # type: ignore[attr-defined]
    assert env in err[0]
    assert "Traceback" not in res.output  # type: ignore[attr-defined]
    # refused before any work: well under the time one trajectory of the request would take
    assert res.elapsed < 20.0  # type: ignore[attr-defined]
    return err[0]


def _sim(paper: Path, out: Path, *sets: str) -> object:
    s = [a for kv in sets for a in ("--set", kv)]
    return _run(
        "simulate",
        "--model",
        str(paper / "model.yaml"),
        "--controller",
        str(paper / "mbc.yaml"),
        "--config",
        str(paper / "simulate.yaml"),
        "--out",
        str(out),
        *s,
    )


@pytest.mark.parametrize("dt", ["1e-300", "5e-324"])
def test_a_step_of_1e_300_s_is_refused_naming_the_override_and_limit(paper_dir: Path, tmp_path: Path, dt: str) -> None:
    out = tmp_path / "t.h5"
    line = _refusal(_sim(paper_dir, out, f"integrator.dt_s={dt}"), "ORTHOSIS_LIMIT_STEPS")
    assert f"--set integrator.dt_s={dt}: " in line  # the value is the override's, not simulate.yaml's
    assert "integration steps" in line
    assert not out.exists()


def test_a_sample_rate_of_1e12_hz_is_refused_with_the_sample_count(paper_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "t.h5"
    res = _sim(paper_dir, out, "integrator.method=RK45", "integrator.sample_rate_hz=1e12")
    line = _refusal(res, "ORTHOSIS_LIMIT_SAMPLES")
    assert "5e+12 stored samples" in line and "integrator.sample_rate_hz" in line
    assert not out.exists()


def test_a_1e5_by_1e5_viability_grid_is_refused_with_its_cell_count(paper_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "v.h5"
    res = _run(
        "viability",
        "--model",
        str(paper_dir / "model.yaml"),
        "--controller",
        str(paper_dir / "mbc.yaml"),
        "--config",
        str(paper_dir / "viability.yaml"),
        "--set",
        "grid.knee_points=100000",
        "--set",
        "grid.hip_points=100000",
        "--out",
        str(out),
    )
    line = _refusal(res, "ORTHOSIS_LIMIT_CELLS")
    assert "--set grid.knee_points=100000: " in line and "1e+10 grid cells" in line
    assert not out.exists()


def test_1e9_synthesis_starts_are_refused(paper_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "s.h5"
    res = _run(
        "synthesize",
        "--model",
        str(paper_dir / "model.yaml"),
        "--type",
        "mbc",
        "--config",
        str(paper_dir / "synthesize_mbc.yaml"),
        "--set",
        "starts=1000000000",
        "--set",
        "sampling_budget=1000000000",
        "--out",
        str(out),
    )
    line = _refusal(res, "ORTHOSIS_LIMIT_STARTS")
    assert "--set starts=1000000000: " in line and "1e+09 synthesis starts" in line
    assert not out.exists()


def test_a_rig_control_rate_of_1e12_hz_is_refused() -> None:
    with pytest.raises(FieldError, match="ORTHOSIS_LIMIT_SAMPLES"):
        RigConfig(control_rate_hz=1e12)


def test_a_201_by_201_map_and_a_1000_start_synthesis_pass_the_guards_without_a_flag() -> None:
    cfg = from_mapping(ViabilityConfig, {"grid": {"knee_points": 201, "hip_points": 201}})
    assert cfg.grid.n_cells == 40401
    assert from_mapping(PolePlacementConfig, {"starts": 1000, "sampling_budget": 2_000_000}).starts == 1000
    # and the shipped robustness map's size (200 draws) on a 201 x 201 grid as well
    big = {"knee_points": 201, "hip_points": 201}
    rob = from_mapping(RobustnessConfig, {"map": {"enabled": True, "draws": 200, "grid": big}})
    assert rob.map.draws == 200


def test_a_limit_is_raised_through_its_environment_variable(monkeypatch: pytest.MonkeyPatch) -> None:
    grid = {"grid": {"knee_points": 1001, "hip_points": 1001}}
    with pytest.raises(ConfigError, match="ORTHOSIS_LIMIT_CELLS"):
        from_mapping(ViabilityConfig, grid)
    monkeypatch.setenv("ORTHOSIS_LIMIT_CELLS", "2e6")
    monkeypatch.setenv("ORTHOSIS_LIMIT_WORK", "1e13")
    assert from_mapping(ViabilityConfig, grid).grid.n_cells == 1001 * 1001


def test_a_bad_limit_variable_is_one_config_error(monkeypatch: pytest.MonkeyPatch) -> None:
    for text in ("abc", "-1", "0", "nan"):
        monkeypatch.setenv("ORTHOSIS_LIMIT_STEPS", text)
        with pytest.raises(ConfigError, match="ORTHOSIS_LIMIT_STEPS"):
            limits.limit("steps")


def test_a_limit_below_a_built_in_default_is_exit_2_not_an_internal_error(
    paper_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("ORTHOSIS_LIMIT_SAMPLES", "10")
    res = _sim(paper_dir, tmp_path / "t.h5")
    _refusal(res, "ORTHOSIS_LIMIT_SAMPLES")


def test_the_whole_job_is_bounded_as_well_as_each_trajectory() -> None:
    # 1001 x 999 cells of 5000 steps: each cell is small, the job is not
    with pytest.raises(FieldError, match="ORTHOSIS_LIMIT_WORK"):
        ViabilityConfig(grid=GridConfig(knee_points=1000, hip_points=1000), duration_s=60.0)
    # each sample is 1e7 steps (allowed), the trajectory 5e10
    with pytest.raises(FieldError, match="ORTHOSIS_LIMIT_STEPS"):
        SimulateConfig(integrator=IntegratorSettings(dt_s=1e-10))


@pytest.mark.parametrize(
    ("sets", "env", "key"),
    [
        # the override is named when it set the key the guard names; a key only the combination breaks names the file
        (["cma.popsize=1000000000"], "ORTHOSIS_LIMIT_CANDIDATES", "--set cma.popsize=1000000000: "),
        (["cma.restarts=5000"], "ORTHOSIS_LIMIT_CANDIDATES", "design_mbc.yaml: cma.popsize: "),
        (
            ["cma.max_generations=1000000000000", "cma.max_evaluations=1000000000000"],
            "ORTHOSIS_LIMIT_WORK",
            "design_mbc.yaml: cma: ",
        ),
    ],
)
def test_a_design_search_too_big_to_run_is_refused_naming_the_cma_key(
    paper_dir: Path, tmp_path: Path, sets: list[str], env: str, key: str
) -> None:
    out = tmp_path / "d.h5"
    args = ["synthesize", "--model", str(paper_dir / "model.yaml"), "--type", "mbc", "--objective", "viability"]
    args += ["--config", str(paper_dir / "design_mbc.yaml"), *(a for kv in sets for a in ("--set", kv))]
    line = _refusal(_run(*args, "--out", str(out)), env)
    assert key in line
    assert not out.exists()


def test_the_shipped_and_fine_designs_pass_the_search_guards() -> None:
    from orthosis_cli.design.search import DesignConfig

    # the shipped budgets (DESIGN=fine: 13 x 33 grid, 5 s, 1 IPOP restart, Pareto at three limits)
    cfg = from_mapping(DesignConfig, {})
    assert cfg.cma.evaluations_bound() == 16 * 40 + 32 * 40
    # and a search four times as long on the same grid runs without a flag
    from_mapping(DesignConfig, {"cma": {"max_generations": 160, "max_evaluations": 16000}})


@pytest.mark.slow
def test_a_lowered_work_limit_refuses_only_the_designs_that_exceed_it(paper_dir: Path, tmp_path: Path) -> None:
    # the built-in design is never built at import time, where it would be judged against a limit meant for
    # another job: a pole-placement synthesis under a low ORTHOSIS_LIMIT_WORK runs
    import os
    import subprocess
    import sys

    env = {**os.environ, "ORTHOSIS_LIMIT_WORK": "2e7"}
    args = [sys.executable, "-m", "orthosis_cli", "synthesize", "--model", str(paper_dir / "model.yaml")]
    args += ["--type", "mbc", "--config", str(paper_dir / "synthesize_mbc.yaml"), "--set", "starts=1"]
    res = subprocess.run([*args, "--out", str(tmp_path / "s.h5")], env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr


def test_a_shank_threshold_search_finer_than_the_sensor_is_refused_naming_the_key(tmp_path: Path) -> None:
    # found by make fuzz: search_points x 1e3 ran 201000 least-squares fits (minutes)
    from orthosis_cli.identify.shank import ShankIdentConfig

    with pytest.raises(FieldError, match=r"must be in 3\.\.10001, got 201000"):
        ShankIdentConfig(search_points=201000)
    assert ShankIdentConfig(search_points=10001).search_points == 10001
