"""``orthosis savable``: the collocation's dynamics, its verdicts, the replay check and the command."""

from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from orthosis_cli.cli.app import app
from orthosis_cli.config import from_mapping
from orthosis_cli.control.controllers import make_controller, read_spec
from orthosis_cli.errors import ArtefactError
from orthosis_cli.model import Model
from orthosis_cli.model.plant import Plant
from orthosis_cli.report.common import possible
from orthosis_cli.savable.cells import INFEASIBLE_CODE, SAVABLE, UNDECIDED, UNVERIFIED, solve_cell
from orthosis_cli.savable.config import SavableConfig
from orthosis_cli.savable.replay import replay
from orthosis_cli.savable.store import read_savable
from orthosis_cli.savable.transcription import Transcription, dynamics_function
from orthosis_cli.sim import viability as vb
from orthosis_cli.sim.viability import initial_states

runner = CliRunner()


def _cfg(**kw: object) -> SavableConfig:
    return from_mapping(SavableConfig, kw)


def test_the_collocation_dynamics_are_plant_accel_and_model_zmp(model: Model) -> None:
    plant = Plant(model)
    F = dynamics_function(model, plant)
    rng = np.random.default_rng(3)
    a = model.params.assumptions
    for _ in range(20):
        x = np.concatenate([[math.pi / 2], [0.0, 0.0], np.zeros(3)]) + rng.normal(0, [0.2, 0.4, 0.4, 1, 1, 1])
        u = rng.normal(0, 8, 2)
        xdot, path = (np.asarray(v, dtype=float).ravel() for v in F(x, u, 0.0, 0.0))
        qdd = plant.accel(x[:3], x[3:], u)
        np.testing.assert_allclose(xdot[3:], qdd, rtol=1e-12, atol=1e-10)
        zmp = float(model.zmp(x[:3], x[3:], qdd))
        fy = path[3]
        # the path rows are the ZMP's inequalities multiplied out by the vertical reaction
        assert path[1] == pytest.approx((zmp - a.support_heel_m) * fy, rel=1e-9, abs=1e-9)
        assert path[2] == pytest.approx((zmp - a.support_toe_m) * fy, rel=1e-9, abs=1e-9)
        assert path[0] == x[1]


def test_the_replay_judges_the_zmp_of_each_state_with_the_torque_of_that_instant(model: Model) -> None:
    # intervals one replay step long: the replay evaluates the ZMP once per interval, at its start, and
    # then at the end.  Each must be the ZMP of the boundary state with the boundary torque.  With the
    # torque of the step's midpoint instead (ramps of 2.7 and 4 Nm a millisecond here: 6 mm off) the
    # knee -30, hip 40 start of the coarse map was unverified, 3.1 mm past the toe; judged this way it is
    # savable (alone on a 1 x 1 grid)
    from orthosis_cli.savable.transcription import Solution

    cfg = _cfg()
    plant = Plant(model, cfg.plant)
    rng = np.random.default_rng(7)
    n = 6
    t = np.arange(n + 1) * cfg.replay.dt_s
    spread = [0.02, 0.05, 0.05, 0.3, 0.3, 0.3]
    x = np.tile([math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0], (n + 1, 1)) + rng.normal(0, spread, (n + 1, 6))
    u = np.stack([np.linspace(-8.0, 8.0, n + 1), np.linspace(12.0, -12.0, n + 1)], axis=1)
    sol = Solution("Solve_Succeeded", 0, 0.0, t, x, u, np.zeros(0), 0.0)
    rep = replay(model, cfg, sol)
    zmp = model.zmp(x[:, :3], x[:, 3:], plant.accel(x[:, :3], x[:, 3:], u))
    assert rep.zmp_min_m == pytest.approx(float(zmp.min()), abs=1e-9)
    assert rep.zmp_max_m == pytest.approx(float(zmp.max()), abs=1e-9)


def test_the_mesh_starts_at_the_first_interval_and_fills_the_horizon() -> None:
    t = _cfg().mesh
    h = np.diff(t)
    assert t[0] == 0.0 and t[-1] == pytest.approx(5.0)
    assert h[0] == pytest.approx(0.005, rel=1e-6)
    assert np.all(np.diff(h) > 0)
    assert np.allclose(np.diff(_cfg(collocation={"first_interval_s": None, "intervals": 10}).mesh), 0.5)


@pytest.mark.parametrize(
    ("sets", "key"),
    [
        ({"duration_s": 0.0}, "duration_s"),
        ({"duration_s": -1.0}, "duration_s"),
        ({"torque_limit_nm": 0.0}, "torque_limit_nm"),
        ({"thresholds": {"settle_band_deg": 1e-5}}, "settle_band_deg"),
        ({"collocation": {"first_interval_s": 0.2}}, "first_interval_s"),
    ],
)
def test_bad_savable_configs_are_refused_naming_the_key(sets: dict, key: str) -> None:
    with pytest.raises(ValueError, match=key):
        _cfg(**sets)


def _invoke(*args: str) -> object:
    return runner.invoke(app, list(args))


def test_bad_input_is_one_line_and_exit_2_before_any_work(paper_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "s.h5"
    base = ["savable", "--model", str(paper_dir / "model.yaml"), "--out", str(out), "--workers", "1"]
    cases = {
        "duration_s": ["--set", "duration_s=0"],
        "torque_limit_nm": ["--set", "torque_limit_nm=-1"],
        "settle_band_deg": ["--set", "thresholds.settle_band_deg=0.00001"],
        "balanced": ["--set", "grid.knee_deg=[-89.0,-88.0]", "--set", "grid.hip_deg=[-89.0,-88.0]"],
    }
    for key, extra in cases.items():
        r = _invoke(*base, *extra)
        assert r.exit_code == 2, (key, r.output)
        lines = [ln for ln in r.output.splitlines() if ln.strip()]
        assert len(lines) == 1 and key in lines[0], (key, r.output)
        assert not out.exists()


@pytest.mark.slow
def test_an_upright_start_is_savable_with_an_optimum_the_replay_confirms(model: Model) -> None:
    cfg = _cfg()
    tr = Transcription(model, cfg)
    x0 = initial_states(model, np.array([-5.0]), np.array([10.0]))[0]
    code, sol, rep, _, _ = solve_cell(tr, x0, None)
    assert code == SAVABLE
    assert rep.passed and rep.max_defect_deg <= cfg.replay.defect_deg
    assert np.abs(sol.u).max() <= cfg.torque_limit_nm + 1e-6
    assert np.degrees(np.abs(sol.x[-1, :3] - [math.pi / 2, 0, 0])).max() <= 2.0
    # the replay fails a solution whose torques were tampered with
    bad = type(sol)(**{**sol.__dict__, "u": sol.u + 3.0})
    assert not replay(model, cfg, bad).passed


@pytest.mark.slow
def test_a_start_beyond_the_torque_limit_is_not_savable(model: Model) -> None:
    # a deep crouch with the limit at 2 Nm: nothing can hold the knee, let alone stand up
    cfg = _cfg(torque_limit_nm=2.0)
    tr = Transcription(model, cfg)
    x0 = initial_states(model, np.array([-25.0]), np.array([40.0]))[0]
    code, *_ = solve_cell(tr, x0, None)
    assert code in (INFEASIBLE_CODE, UNDECIDED)


@pytest.mark.slow
def test_the_speed_limit_bounds_the_knee_and_hip_of_an_optimum_and_its_replay(model: Model) -> None:
    # knee -30, hip 60 deg: the unbounded optimum's hip passes 300 deg/s; under a 200 deg/s bound it still
    # stands up, at the bound; the replay fails a solution whose speeds the bound does not hold
    x0 = initial_states(model, np.array([-30.0]), np.array([60.0]))[0]
    free = _cfg(speed_limit_deg_s=None)
    code, sol, rep, _, _ = solve_cell(Transcription(model, free), x0, None)
    assert code == SAVABLE and rep.max_speed_deg_s > 300.0
    bounded = _cfg(speed_limit_deg_s=200.0)
    code, sol2, rep2, _, _ = solve_cell(Transcription(model, bounded), x0, None)
    assert code == SAVABLE
    assert np.degrees(np.abs(sol2.x[:, 4:])).max() <= 200.0 + 1e-4
    assert 199.0 <= rep2.max_speed_deg_s <= 200.0 + bounded.replay.speed_tol_deg_s
    assert not replay(model, bounded, sol).passed


def _saved_by(model: Model, spec_path: object, vcfg: vb.ViabilityConfig, K: np.ndarray, H: np.ndarray) -> np.ndarray:
    """Cells the controller stands up: viable, settled within the horizon, peak torque within the limit."""
    spec = spec_path if not isinstance(spec_path, Path) else read_spec(spec_path)
    res = vb.compute_cells(model, make_controller(spec, model), vcfg, K, H)
    return (res["outcome"] == vb.VIABLE) & np.isfinite(res["settling_time_s"]) & (res["peak_torque_nm"] <= 17.2)


@pytest.mark.slow
def test_every_start_a_controller_stands_up_within_the_limit_is_savable_or_undecided(
    model: Model, paper_dir: Path
) -> None:
    from dataclasses import replace

    from orthosis_cli.design.cmaes import CMAConfig
    from orthosis_cli.design.search import DesignConfig, ParetoConfig, StartConfig, design

    knee, hip = np.meshgrid([-20.0, -12.5, -5.0], [0.0, 20.0, 40.0], indexing="ij")
    K, H = knee.ravel(), hip.ravel()
    vcfg = vb.ViabilityConfig(
        grid=vb.GridConfig(knee_deg=(-20.0, -5.0), hip_deg=(0.0, 40.0), knee_points=3, hip_points=3)
    )
    dcfg = DesignConfig(
        grid=vcfg.grid,
        cma=CMAConfig(popsize=6, max_generations=3, restarts=0),
        pareto=ParetoConfig(enabled=False),
        held_out=replace(DesignConfig().held_out, enabled=False),
        start=StartConfig(kind="controller", controller="mbc.yaml"),
    )
    designed = design(model, "mbc", dcfg, seed=0, start=read_spec(paper_dir / "mbc.yaml")).spec
    saved = {
        "paper MBC": _saved_by(model, paper_dir / "mbc.yaml", vcfg, K, H),
        "paper LQR": _saved_by(model, paper_dir / "lqr.yaml", vcfg, K, H),
        "designed MBC": _saved_by(model, designed, vcfg, K, H),
    }
    union = np.logical_or.reduce(list(saved.values()))
    assert union.sum() >= 2, "the grid must hold starts some controller stands up"
    cfg = _cfg()
    tr = Transcription(model, cfg)
    X0 = initial_states(model, K, H)
    verdicts = {}
    for i in np.nonzero(union)[0]:
        verdicts[(K[i], H[i])] = solve_cell(tr, X0[i], None)[0]
    wrong = {c: v for c, v in verdicts.items() if v == INFEASIBLE_CODE}
    assert not wrong, f"starts a controller stands up called infeasible: {wrong} ({saved})"
    assert any(v == SAVABLE for v in verdicts.values())
    assert all(v in (SAVABLE, UNDECIDED, UNVERIFIED) for v in verdicts.values())


GRID = ["--set", "grid.knee_points=2", "--set", "grid.hip_points=1", "--set", "grid.knee_deg=[-10.0,-5.0]"]
GRID += ["--set", "grid.hip_deg=[10.0,10.0]", "--set", "chunk_cells=1"]


@pytest.fixture(scope="module")
def two_cell_map(paper_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``savable.h5`` of two starts near upright, in a results folder of its own, written by the command."""
    d = tmp_path_factory.mktemp("savable")
    base = ["savable", "--model", str(paper_dir / "model.yaml"), "--config", str(paper_dir / "savable.yaml"), *GRID]
    r = _invoke(*base, "--out", str(d / "savable.h5"), "--workers", "2", "--json")
    assert r.exit_code == 0, r.output
    (d / "savable.json").write_text(r.stdout)
    return d / "savable.h5"


@pytest.mark.slow
def test_two_shards_merge_into_the_map_of_one_run(paper_dir: Path, tmp_path: Path, two_cell_map: Path) -> None:
    grid = GRID
    base = ["savable", "--model", str(paper_dir / "model.yaml"), "--config", str(paper_dir / "savable.yaml"), *grid]
    one = two_cell_map
    shards = []
    for k in (1, 2):
        p = tmp_path / f"s{k}.h5"
        r = _invoke(*base, "--out", str(p), "--workers", "1", "--shard", f"{k}/2")
        assert r.exit_code == 0, r.output
        shards.append(p)
    assert (read_savable(shards[0]).outcome == -1).sum() == 1  # the other shard's cell
    merged = tmp_path / "merged.h5"
    r = _invoke("merge", *map(str, shards), "--out", str(merged), "--json")
    assert r.exit_code == 0, r.output
    a, b = read_savable(one), read_savable(merged)
    np.testing.assert_array_equal(a.outcome, b.outcome)
    np.testing.assert_allclose(a.maps["effort_nm2s"], b.maps["effort_nm2s"], rtol=1e-9, equal_nan=True)
    np.testing.assert_allclose(a.u, b.u, rtol=1e-9, equal_nan=True)
    assert a.fractions == b.fractions and b.complete
    with h5py.File(merged) as fh:
        assert json.loads(fh["outcome"].attrs["names"])[0] == "savable"
        assert fh.attrs["kind"] == "orthosis/savable"
    # a shard of another grid is refused by name
    other = tmp_path / "other.h5"
    r = _invoke(*base, "--set", "grid.hip_deg=[12.0,12.0]", "--out", str(other), "--workers", "1", "--shard", "2/2")
    assert r.exit_code == 0, r.output
    r = _invoke("merge", str(shards[0]), str(other), "--out", str(tmp_path / "bad.h5"))
    assert r.exit_code == 2 and "different map" in r.output


def test_the_report_gives_each_controller_its_fraction_of_the_possible(paper_dir: Path, two_cell_map: Path) -> None:
    from orthosis_cli.report.savable import section_savable

    d = two_cell_map.parent
    vb_args = ["viability", "--model", str(paper_dir / "model.yaml"), "--config", str(paper_dir / "viability.yaml")]
    for name in ("paper_mbc", "paper_lqr"):
        ctl = paper_dir / f"{name.split('_')[1]}.yaml"
        r = _invoke(*vb_args, *GRID, "--controller", str(ctl), "--out", str(d / f"sav_cmp_{name}.h5"), "--overwrite")
        assert r.exit_code == 0, r.output
    smap = read_savable(two_cell_map)
    lines = section_savable(d)
    text = "\n".join(lines)
    n_sav = int((smap.outcome == 0).sum())
    assert f"savable {100 * smap.fractions['savable']:.1f}%" in text
    rows = [ln for ln in lines if ln.startswith("| MBC | paper's") or ln.startswith("| LQR structure | paper's")]
    assert len(rows) == 2
    for row, name in zip(rows, ("paper_mbc", "paper_lqr"), strict=True):
        saved = _saved_by(
            model_of(paper_dir),
            paper_dir / f"{name.split('_')[1]}.yaml",
            _two_cell_vcfg(paper_dir),
            np.array([-10.0, -5.0]),
            np.array([10.0, 10.0]),
        )
        both = int((saved & (smap.outcome.ravel() == 0)).sum())
        assert f"({both} of {n_sav})" in row
        assert row.split("|")[5].strip() == "0"  # no start a controller stands up is called infeasible
        # the same count as make plan-held-out prints it
        got = possible(d / f"sav_cmp_{name}.h5", two_cell_map)
        assert (got["savable"], got["stood_up"]) == (n_sav, both)
        assert len(got["lost_knee_hip_deg"]) == n_sav - both
    # a map of another grid is refused, not compared cell by cell
    other = d / "other_grid.h5"
    r = _invoke(
        *vb_args,
        *GRID,
        "--set",
        "grid.hip_deg=[12.0,12.0]",
        "--controller",
        str(paper_dir / "mbc.yaml"),
        "--out",
        str(other),
        "--overwrite",
    )
    assert r.exit_code == 0, r.output
    with pytest.raises(ArtefactError, match="not on"):
        possible(other, two_cell_map)


def model_of(paper_dir: Path) -> Model:
    from orthosis_cli.model.io import load_model

    return load_model(paper_dir / "model.yaml")


def _two_cell_vcfg(paper_dir: Path) -> vb.ViabilityConfig:
    from orthosis_cli.config import load

    return load(vb.ViabilityConfig, paper_dir / "viability.yaml", [g for g in GRID if g != "--set"])


@pytest.mark.slow
def test_an_interrupted_savable_map_resumes_into_the_map_of_one_run(
    paper_dir: Path, model: Model, tmp_path: Path, two_cell_map: Path
) -> None:
    from orthosis_cli.artefacts import SAVABLE_KIND, Provenance
    from orthosis_cli.config import dump_yaml, load
    from orthosis_cli.errors import ConfigError, InterruptedRunError
    from orthosis_cli.savable import store
    from orthosis_cli.shards import partial_path

    sets = [GRID[i + 1] for i in range(0, len(GRID), 2)]
    cfg = load(SavableConfig, paper_dir / "savable.yaml", sets)
    out = tmp_path / "resumed.h5"
    prov = Provenance(SAVABLE_KIND, config_yaml=dump_yaml(cfg))
    with pytest.raises(InterruptedRunError, match=r"1 of 2 chunks kept in .*--resume"):
        store.run(model, cfg, out, prov, stop_after=1)
    assert partial_path(out).exists() and not out.exists()
    with pytest.raises(Exception, match="pass --resume to continue it or --overwrite"):
        store.run(model, cfg, out, prov)
    other = load(SavableConfig, paper_dir / "savable.yaml", [*sets, "torque_limit_nm=15.0"])
    with pytest.raises(ConfigError, match="cannot resume, the config differs"):
        store.run(model, other, out, prov, resume=True)
    r = store.run(model, cfg, out, prov, resume=True)
    assert (r.chunks_run, r.chunks_total) == (1, 2)
    assert not partial_path(out).exists()
    a, b = read_savable(two_cell_map), read_savable(out)
    np.testing.assert_array_equal(a.outcome, b.outcome)
    np.testing.assert_allclose(a.u, b.u, rtol=1e-9, equal_nan=True)
    assert a.fractions == b.fractions and b.complete
