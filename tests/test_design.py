"""``synthesize --objective viability``: the score, its constraints, the search and the command."""

from __future__ import annotations

import json
import math
import os
import signal
import threading
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from orthosis_cli.cli.app import app
from orthosis_cli.control.controllers import read_spec
from orthosis_cli.design.cmaes import CMAConfig
from orthosis_cli.design.objective import Criteria, ScoreWeights, combine, judge_cells
from orthosis_cli.design.parametrisation import make_parametrisation
from orthosis_cli.design.search import DesignConfig, ParetoConfig, StartConfig, design, held_out_grid
from orthosis_cli.errors import ConfigError, InterruptedRunError
from orthosis_cli.model import Model
from orthosis_cli.parallel import SerialExecutor, ThreadExecutor
from orthosis_cli.sim import kernel
from orthosis_cli.sim.viability import GridConfig

runner = CliRunner()
HYPER = math.radians(2.0)
BAND = math.radians(2.0)
CR = Criteria(
    n_steps=1000,
    hyper_rad=HYPER,
    band_rad=BAND,
    destab_rad=math.radians(95.0),
    heel_m=-0.035,
    toe_m=0.110,
    torque_limit_nm=17.2,
)
W = ScoreWeights()


def _row(**kw: float) -> np.ndarray:
    """A kernel result row of a cell that ran to the end, viable, settled, within every limit."""
    base = {
        "peak_torque_knee_nm": 5.0,
        "peak_torque_hip_nm": 10.0,
        "max_knee_rad": -0.1,
        "max_dev_rad": 0.5,
        "zmp_min_m": -0.02,
        "zmp_max_m": 0.05,
        "n_outside_support": 0.0,
        "last_outside_band": 300.0,
        "n_samples": 1001.0,
        "stopped_step": 1000.0,
        "first_failure_step": -1.0,
        "final_dev_rad": 0.01,
        "final_speed_rad_s": 0.0,
        "peak_speed_rad_s": 3.0,
    }
    base.update(kw)
    return np.array([base[f] for f in kernel.CELL_FIELDS])


def _small(**kw: object) -> DesignConfig:
    cfg = DesignConfig(
        grid=GridConfig(knee_deg=(-25.0, -5.0), hip_deg=(0.0, 50.0), knee_points=3, hip_points=3),
        cma=CMAConfig(popsize=6, max_generations=4, restarts=0),
        pareto=ParetoConfig(enabled=False),
        held_out=replace(DesignConfig().held_out, enabled=False),
    )
    return replace(cfg, **kw)  # type: ignore[arg-type]


def test_a_cell_counts_when_viable_settled_and_within_the_torque_limit() -> None:
    rows = np.stack(
        [
            _row(),
            _row(max_knee_rad=HYPER + 1e-6),  # hyperextended
            _row(n_outside_support=3.0, zmp_min_m=-0.04),  # ZMP exit at the heel
            _row(peak_torque_hip_nm=17.3),  # above the actuators' limit
            _row(final_dev_rad=BAND + 1e-3),  # did not end inside the settling band
            _row(stopped_step=400.0, first_failure_step=400.0, max_knee_rad=HYPER),  # cut at its first failure
        ]
    )
    v = judge_cells(rows, CR, W)
    assert v.counts.tolist() == [True, False, False, False, False, False]
    assert v.viable.tolist() == [True, False, False, True, True, False]
    # margins: the binding distance, normalised; positive only where the cell counts
    knee = (HYPER + 0.1) / math.radians(2.0)
    zmp = min(-0.02 + 0.035, 0.110 - 0.05) / W.zmp_scale_m
    torque = (17.2 - 10.0) / W.torque_scale_nm
    settle = (BAND - 0.01) / BAND
    assert v.margin[0] == pytest.approx(min(knee, zmp, torque, settle, 1.0))
    assert v.margin[2] == pytest.approx((-0.04 + 0.035) / W.zmp_scale_m)
    assert v.margin[3] == pytest.approx((17.2 - 17.3) / W.torque_scale_nm)
    assert v.margin[5] == pytest.approx(-1.0 + 400 / 1000)
    assert np.all(v.margin[1:] <= 0)


def test_the_torque_limit_switches_a_cell_off_exactly_above_the_limit() -> None:
    at = judge_cells(np.stack([_row(peak_torque_hip_nm=17.2)]), CR, W)
    above = judge_cells(np.stack([_row(peak_torque_hip_nm=np.nextafter(17.2, 18.0))]), CR, W)
    assert at.counts[0] and not above.counts[0]
    free = judge_cells(np.stack([_row(peak_torque_hip_nm=40.0)]), replace(CR, torque_limit_nm=math.inf), W)
    assert free.counts[0]


def test_the_score_is_the_counted_fraction_plus_margin_minus_the_crouch_and_gain_penalties() -> None:
    rows = np.stack([_row(), _row(), _row(max_knee_rad=HYPER + 0.01), _row(peak_torque_knee_nm=20.0)])
    v = judge_cells(rows, CR, W)
    s = combine(v, crouch=0, stable=True, w=W, linear_stability=False)
    assert s.fraction == 0.5 and s.crouch_counts
    assert s.score == pytest.approx(0.5 + W.margin * float(np.mean(v.margin)))
    no_crouch = combine(v, crouch=2, stable=True, w=W, linear_stability=False)
    # a failing crouch costs between half and all of w_c, graded by its own margin (here -0.01 rad / 2 deg)
    m_c = -0.01 / math.radians(W.knee_scale_deg)
    assert v.margin[2] == pytest.approx(m_c)
    assert no_crouch.score == pytest.approx(s.score - W.crouch * (1 - m_c) / 2) and not no_crouch.crouch_counts
    worse = judge_cells(np.stack([_row(max_knee_rad=HYPER + 0.03), *rows[1:]]), CR, W)
    assert combine(worse, crouch=0, stable=True, w=W, linear_stability=False).score < s.score - W.crouch / 2
    unstable = combine(v, crouch=0, stable=False, w=W, linear_stability=True)
    assert unstable.score == pytest.approx(s.score - W.stability)
    over = combine(v, crouch=0, stable=True, w=W, linear_stability=False, gain_excess=0.25)
    assert over.score == pytest.approx(s.score - W.gain_limits * 1.25)
    assert s.peak_torque_nm == 10.0


def test_unit_coordinates_map_the_mbc_gain_limits_onto_the_unit_box(model: Model, paper_dir: Path) -> None:
    par = make_parametrisation("mbc", model)
    paper = read_spec(paper_dir / "mbc.yaml")
    x = par.point_of(paper, model)
    assert np.array_equal(x, paper.mbc.as_array())  # type: ignore[union-attr]
    np.testing.assert_allclose(par.from_unit(par.to_unit(x)), x, atol=1e-12)
    # a unit-box corner reaches a gain limit exactly on the parallelepiped's rows
    y = np.ones(8)
    y0, M, lim = par.gain_map  # type: ignore[misc]
    entries = np.abs(y0 + M @ par.from_unit(y)) / lim
    assert np.isclose(entries, 1.0).sum() >= 8
    lin = make_parametrisation("linear", model)
    assert lin.gain_excess(lin.from_unit(np.ones(12))) == 0.0


def test_the_held_out_grid_is_finer_and_misses_every_design_point() -> None:
    g = GridConfig(knee_deg=(-30.0, 0.0), hip_deg=(-20.0, 60.0), knee_points=13, hip_points=33)
    h = held_out_grid(g, 2)
    assert (h.knee_points, h.hip_points) == (24, 64)
    k, hh = g.axes()
    kh, hhh = h.axes()
    assert np.min(np.abs(kh[:, None] - k[None, :])) == pytest.approx(0.625)
    assert np.min(np.abs(hhh[:, None] - hh[None, :])) == pytest.approx(0.625)
    assert k[0] < kh[0] < kh[-1] < k[-1]


def test_a_small_design_improves_on_its_start(model: Model, paper_dir: Path) -> None:
    cfg = _small(start=StartConfig(kind="controller", controller="mbc.yaml"))
    res = design(model, "mbc", cfg, seed=0, start=read_spec(paper_dir / "mbc.yaml"))
    assert res.score.score > res.start_score.score
    # the start, four generations of six, and pycma's evaluation of its final mean
    assert len(res.history) == 4 and len(res.candidates) == 1 + 4 * 6 + 1
    assert res.spec.type == "mbc"


def test_the_same_seed_gives_the_same_gains_for_any_number_of_workers(model: Model) -> None:
    cfg = _small(cma=CMAConfig(popsize=6, max_generations=3, restarts=0))
    a = design(model, "linear", cfg, seed=5, executor=SerialExecutor())
    with ThreadExecutor(2) as ex:
        b = design(model, "linear", cfg, seed=5, executor=ex)
    assert a.x.tobytes() == b.x.tobytes()
    assert [c.score.score for c in a.candidates] == [c.score.score for c in b.candidates]
    c = design(model, "linear", cfg, seed=6)
    assert c.x.tobytes() != a.x.tobytes()


def test_an_lqr_design_starts_from_pole_placement_weights(model: Model) -> None:
    par = make_parametrisation("lqr", model)
    x = np.linspace(-0.5, 0.5, par.n)
    from orthosis_cli.control.lqr import weights_from_vector

    Q, R = weights_from_vector(x)
    spec = par.spec(x)
    np.testing.assert_allclose(par.point_of(spec, model, Q, R), x, atol=1e-12)
    with pytest.raises(Exception, match="LQR weights"):
        par.point_of(spec, model)


def test_a_design_grid_without_a_balanced_start_is_refused_before_any_work(model: Model) -> None:
    cfg = _small(grid=GridConfig(knee_deg=(-95.0, -90.0), hip_deg=(0.0, 2.0), knee_points=2, hip_points=2))
    with pytest.raises(ConfigError, match="no cell has a balanced initial condition"):
        design(model, "mbc", cfg)


def test_ctrl_c_stops_between_generations_and_writes_nothing(model: Model, tmp_path: Path) -> None:
    cfg = _small(cma=CMAConfig(popsize=6, max_generations=200, restarts=0, tolfun=1e-12))
    seen: list[int] = []

    def progress(stage: str, g: int, best: float, sigma: float) -> None:
        seen.append(g)
        if g == 2:
            threading.Thread(target=os.kill, args=(os.getpid(), signal.SIGINT)).start()

    with pytest.raises(InterruptedRunError, match=r"interrupted after \d+ generations .*nothing was written"):
        design(model, "linear", cfg, seed=1, progress=progress)
    assert 2 <= max(seen) < 10


def _cli(paper_dir: Path, out: Path, *extra: str) -> object:
    args = ["synthesize", "--model", str(paper_dir / "model.yaml"), "--type", "mbc", "--objective", "viability"]
    args += ["--set", "grid.knee_points=3", "--set", "grid.hip_points=3", "--set", "cma.popsize=4"]
    args += ["--set", "cma.max_generations=2", "--set", "pareto.max_generations=1", "--workers", "2"]
    return runner.invoke(app, [*args, "--out", str(out), *extra])


def test_cli_viability_design_writes_the_artefact_gains_and_front(paper_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "design.h5"
    res = _cli(paper_dir, out, "--start", str(paper_dir / "mbc.yaml"), "--plot", str(tmp_path / "p.png"), "--json")
    assert res.exit_code == 0, res.output  # type: ignore[attr-defined]
    summary = json.loads(res.stdout)  # type: ignore[attr-defined]
    assert summary["objective"] == "viability" and summary["type"] == "mbc"
    assert {"design", "held_out", "pareto", "score", "gains"} <= set(summary)
    with h5py.File(out) as fh:
        assert fh.attrs["kind"] == "orthosis/design"
        assert fh["history/best_score"].shape[0] >= 1
        assert fh["maps/held_out/outcome"].shape == (4, 4)
        assert len(fh["pareto/torque_limit_nm"]) == 4
    spec = read_spec(tmp_path / "design.yaml")
    assert spec.type == "mbc" and spec == read_spec(out)
    assert (tmp_path / "p.png").stat().st_size > 1000
    # the gains run as any controller does
    sim = runner.invoke(
        app,
        [
            *["simulate", "--model", str(paper_dir / "model.yaml"), "--controller", str(tmp_path / "design.yaml")],
            *["--out", str(tmp_path / "t.h5"), "--set", "duration_s=0.2"],
        ],
    )
    assert sim.exit_code == 0, sim.output


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--objective", "ensemble"], "--objective: expected one of pole-placement, viability"),
        (["--set", "torque_limit_nm=0"], "torque_limit_nm: must be a positive number"),
        (["--set", "cma.popsize=1"], "cma.popsize: must be at least 2"),
        (["--set", "mbc_bounds=[5, -5]"], "mbc_bounds: lower bound must be below the upper bound"),
        (["--set", "grid.knee_deg=[-95, -90]", "--set", "grid.hip_deg=[0, 2]"], "no cell has a balanced initial"),
    ],
)
def test_bad_design_input_is_one_line_before_any_work(
    paper_dir: Path, tmp_path: Path, extra: list[str], message: str
) -> None:
    out = tmp_path / "d.h5"
    res = _cli(paper_dir, out, *extra)
    assert res.exit_code in (2, 6), res.output  # type: ignore[attr-defined]
    assert message in res.output  # type: ignore[attr-defined]
    assert not out.exists() and not (tmp_path / "d.yaml").exists()


def test_a_robust_design_scores_the_expected_fraction_over_criterion_2_draws(model: Model, paper_dir: Path) -> None:
    from orthosis_cli.control.controllers import make_controller
    from orthosis_cli.design.search import RobustDesignConfig, design_objective
    from orthosis_cli.sim.robustness import RobustnessConfig, expected_viable_fraction

    grid = GridConfig(knee_deg=(-25.0, -5.0), hip_deg=(0.0, 50.0), knee_points=3, hip_points=4)
    # no torque limit and no crouch: what counts is then exactly robustness's success
    cfg = _small(grid=grid, include_crouch=False, torque_limit_nm=1e6, robust=RobustDesignConfig(draws=5, seed=7))
    spec = read_spec(paper_dir / "lqr.yaml")
    par = make_parametrisation("linear", model)
    score = design_objective(model, par, cfg).scores([par.point_of(spec, model)])[0]
    want = expected_viable_fraction(model, make_controller(spec, model), RobustnessConfig(grid=grid), draws=5, seed=7)
    assert score.fraction == pytest.approx(want, abs=1e-12)
    nominal = design_objective(model, par, replace(cfg, robust=RobustDesignConfig())).scores(
        [par.point_of(spec, model)]
    )[0]
    assert 0.0 < want < 1.0 and want != nominal.fraction


DESIGN_DOC = Path(__file__).resolve().parents[1] / "docs" / "design.md"


def _documented_keys(header: str) -> list[str]:
    """The first column's keys of the table in docs/design.md whose header row starts with ``header``."""
    lines = DESIGN_DOC.read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header))
    keys = []
    for line in lines[start + 2 :]:
        if not line.startswith("| `"):
            break
        keys.append(line.split("`")[1])
    return keys


def test_every_key_of_the_design_summary_score_and_map_is_described_in_the_docs() -> None:
    from orthosis_cli.design.objective import SCORE_FIELDS, infeasible_score
    from orthosis_cli.design.search import MapJudgement

    score_keys = list(infeasible_score().as_dict())
    assert score_keys == list(SCORE_FIELDS)  # /candidates and /pareto store the same parts
    assert _documented_keys("| `score` key |") == score_keys
    one = np.zeros((1, 1))
    m = MapJudgement(one, one, one.astype(np.int8), one.astype(bool), one)
    assert _documented_keys("| `design` / `held_out` key |") == list(m.summary())
    # the score's old viable_fraction counted a cell cut short at its first torque excess as viable
    assert "viable_fraction" not in score_keys


@pytest.mark.parametrize("torque_limit", ["penalty", "saturation"])
def test_the_scores_fractions_are_the_design_maps_when_the_design_set_is_the_grid(
    model: Model, paper_dir: Path, torque_limit: str
) -> None:
    from orthosis_cli.control.controllers import make_controller
    from orthosis_cli.design.search import design_objective, judge_map

    # every cell of this grid has a balanced start; no crouch, no draws: the design set is the grid
    grid = GridConfig(knee_points=7, hip_points=17)
    cfg = replace(DesignConfig(), grid=grid, include_crouch=False, torque_limit=torque_limit)
    spec = read_spec(paper_dir / "lqr.yaml")
    par = make_parametrisation("linear", model)
    score = design_objective(model, par, cfg).scores([par.point_of(spec, model)])[0].as_dict()
    d = judge_map(model, make_controller(spec, model), cfg, grid).summary()
    assert d["cells"] == 7 * 17 and d["outcomes"]["no_balanced_ic"] == 0
    # the score's runs stop at the first failure (a torque excess among them), the map's run to the end
    assert score["fraction"] == d["fraction_counted"]
    assert score["fraction_viable_within_limit"] == d["fraction_viable_within_limit"]
    assert d["fraction_viable"] >= d["fraction_viable_within_limit"] >= d["fraction_counted"] > 0.0
    if torque_limit == "penalty":
        # the paper's LQR needs more than 17.2 Nm from some cells it stands up from
        assert d["fraction_viable"] > d["fraction_viable_within_limit"]
