"""The nonlinear screen of synthesized gains, and the selection that uses it."""

from __future__ import annotations

import json
import re
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from orthosis_cli.cli.app import app
from orthosis_cli.config import from_mapping
from orthosis_cli.control.controllers import MomentumController, load_controller
from orthosis_cli.control.multistart import StartResult
from orthosis_cli.control.objective import ObjectiveConfig
from orthosis_cli.control.problems import MBCProblem
from orthosis_cli.control.selection import select
from orthosis_cli.design.screen import NOT_SCREENED, SCREEN_OUTCOMES, ScreenConfig, ScreenResult, screen_starts
from orthosis_cli.design.synthesis import SynthesisConfig, synthesize
from orthosis_cli.errors import ConfigError, SynthesisError
from orthosis_cli.model import Model
from orthosis_cli.sim.simulate import InitialCondition, SimulateConfig, simulate

runner = CliRunner()


def _paper_mbc_start(model: Model, paper_dir: Path, index: int = 0, feasible: bool = True) -> StartResult:
    ctrl = load_controller(paper_dir / "mbc.yaml", model)
    assert isinstance(ctrl, MomentumController)
    x = ctrl.gains.as_array()
    return StartResult(index=index, x0=x, x=x, J=95.7, iterations=0, evaluations=0, feasible=feasible)


def _problem(model: Model) -> MBCProblem:
    return MBCProblem.build(model, "viscous", ObjectiveConfig())


def test_screen_of_the_paper_mbc_is_the_crouch_to_stand_that_simulate_computes(model: Model, paper_dir: Path) -> None:
    res = screen_starts(model, _problem(model), [_paper_mbc_start(model, paper_dir)], ScreenConfig())
    # the paper's MBC stands up without hyperextending; its ZMP leaves at the heel (about -90 mm)
    assert res.outcomes_of(0) == ["zmp_exit"]
    assert res.passed[0]
    ctrl = load_controller(paper_dir / "mbc.yaml", model)
    traj = simulate(model, ctrl, SimulateConfig(initial=InitialCondition(knee_deg=-23.6, hip_deg=54.0)))
    peak = float(np.abs(traj.u[:, 1:]).max())
    assert res.peak_torque_nm[0, 0] == pytest.approx(peak, rel=0.01)
    assert res.zmp_min_m[0, 0] == pytest.approx(float(traj.zmp.min()), abs=2e-3)


def test_a_peak_torque_limit_fails_a_start_that_exceeds_it(model: Model, paper_dir: Path) -> None:
    cfg = ScreenConfig(max_peak_torque_nm=10.0)
    res = screen_starts(model, _problem(model), [_paper_mbc_start(model, paper_dir)], cfg)
    assert res.outcomes_of(0) == ["zmp_exit"] and res.peak_torque_nm[0, 0] > 10.0
    assert not res.passed[0]


def test_zmp_exit_fails_when_only_viable_is_accepted(model: Model, paper_dir: Path) -> None:
    res = screen_starts(model, _problem(model), [_paper_mbc_start(model, paper_dir)], ScreenConfig(accept=("viable",)))
    assert not res.passed[0]


def test_a_zmp_exit_fails_robustness_viability_design_and_the_common_screen_and_the_looser_default_says_so(
    model: Model, paper_dir: Path, tmp_path: Path
) -> None:
    from orthosis_cli.design.objective import ScoreWeights, judge_cells
    from orthosis_cli.design.search import DesignConfig, criteria
    from orthosis_cli.model.plant import Plant
    from orthosis_cli.sim import kernel, verdict
    from orthosis_cli.sim import robustness as rb
    from orthosis_cli.sim.viability import ZMP_EXIT, ViabilityConfig, compute_cells, initial_states

    # the paper's MBC from the crouch of Sect. 4.1: it stands up, but its ZMP leaves the heel
    ctrl = load_controller(paper_dir / "mbc.yaml", model)
    knee, hip = np.array([-23.6]), np.array([54.0])
    rcfg = rb.RobustnessConfig()
    p, c = kernel.pack(Plant(model, rcfg.plant), ctrl)
    zero = np.zeros(1, dtype=np.int64)
    raw = kernel.run_cells(initial_states(model, knee, hip), p[None], c[None], zero, zero, rb.settings_of(rcfg))
    v = verdict.judge(raw, verdict.Limits.of(rcfg.thresholds))
    assert v.codes().tolist() == [ZMP_EXIT] and not v.viable[0]
    assert not rb.success(raw, rcfg)[0]  # robustness: the nominal crouch task fails
    assert compute_cells(model, ctrl, ViabilityConfig(), knee, hip)["outcome"].tolist() == [ZMP_EXIT]  # viability
    dcfg = DesignConfig()
    cells = judge_cells(raw, criteria(dcfg, rcfg.n_steps, model), ScoreWeights())
    assert not cells.viable[0] and not cells.counts[0]  # a design: the cell does not count
    # the screen by the common rule fails it too
    start = _paper_mbc_start(model, paper_dir)
    common = screen_starts(model, _problem(model), [start], ScreenConfig(accept=verdict.SUCCESS_OUTCOMES))
    assert common.outcomes_of(0) == ["zmp_exit"] and not common.passed[0]
    s = common.summary(0, 0, start.J)
    assert s["rule"] == "common" and s["accepted_failures"] == []
    # the default screen passes it: it is looser, and its output says so
    loose = screen_starts(model, _problem(model), [start], ScreenConfig())
    assert loose.passed[0]
    s = loose.summary(0, 0, start.J)
    assert s["rule"] == "looser" and s["accepted_failures"] == ["zmp_exit"]
    assert ScreenConfig().describe_rule() == (
        "rule: looser (screen.accept: viable, zmp_exit): viability, robustness and design count zmp_exit as a failure"
    )
    with h5py.File(tmp_path / "s.h5", "w") as fh:
        loose.write_h5(fh)
        assert fh["screen"].attrs["rule"] == "looser" and fh["screen"].attrs["accepted_failures"] == "zmp_exit"


def test_a_start_that_is_not_feasible_and_stable_is_not_screened(model: Model, paper_dir: Path) -> None:
    starts = [_paper_mbc_start(model, paper_dir, 0, feasible=False), _paper_mbc_start(model, paper_dir, 1)]
    cfg = ScreenConfig(knee_deg=(-23.6, -10.0), hip_deg=(54.0, 20.0))
    res = screen_starts(model, _problem(model), starts, cfg)
    assert res.outcome.shape == (2, 2)
    assert res.outcome[0].tolist() == [NOT_SCREENED, NOT_SCREENED] and not res.passed[0]
    assert np.all(res.outcome[1] >= 0)
    assert res.outcomes_of(0) == ["not_screened", "not_screened"]


def test_an_initial_condition_without_a_balanced_ankle_is_a_config_error(model: Model, paper_dir: Path) -> None:
    cfg = ScreenConfig(knee_deg=(-60.0,), hip_deg=(-90.0,))
    with pytest.raises(ConfigError, match=r"screen: knee -60 deg, hip -90 deg has no balanced ankle angle"):
        screen_starts(model, _problem(model), [_paper_mbc_start(model, paper_dir)], cfg)


def _fake_screen(passed: list[bool]) -> ScreenResult:
    n = len(passed)
    codes = np.array([[SCREEN_OUTCOMES.index("viable" if p else "both")] for p in passed], dtype=np.int8)
    nan = np.full((n, 1), np.nan)
    return ScreenResult(codes, nan, nan, nan, nan, np.array(passed))


def _start(i: int, J: float, feasible: bool = True) -> StartResult:
    z = np.zeros(8)
    return StartResult(index=i, x0=z, x=z, J=J, iterations=0, evaluations=0, feasible=feasible)


def test_screened_selection_picks_the_lowest_J_among_the_starts_that_pass() -> None:
    starts = [_start(0, 1.0), _start(1, 3.0), _start(2, 2.0), _start(3, 0.5, feasible=False)]
    screen = _fake_screen([False, True, True, True])
    assert select(starts, "lowest-J", screen) == 3
    assert select(starts, "lowest-J-screened", screen) == 2


def test_screened_selection_without_a_passing_start_says_what_the_starts_did() -> None:
    with pytest.raises(SynthesisError, match=r"none of the 2 starts passed the screen \(2 both\)"):
        select([_start(0, 1.0), _start(1, 2.0)], "lowest-J-screened", _fake_screen([False, False]))


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"screen": {"knee_deg": [-23.6, 0.0]}}, "screen.hip_deg: must pair with knee_deg"),
        ({"screen": {"accept": ["upright"]}}, "screen.accept: expected outcomes among viable"),
        ({"screen": {"duration_s": 0.0005}}, "screen.duration_s: must be a whole number of 1 ms steps"),
        # make fuzz's sweep: 1e308 overflowed the step count (exit 70)
        ({"screen": {"duration_s": 1e308}}, "screen.duration_s: must be at most 3600 s"),
        (
            {"selection": "lowest-J-screened", "screen": {"enabled": False}},
            "selection: lowest-J-screened (the default) needs",
        ),
    ],
)
def test_bad_screen_config_names_the_key(overrides: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=re.escape(message)):
        from_mapping(SynthesisConfig, overrides, "<test>")


@pytest.mark.slow
def test_screened_synthesis_chooses_a_passing_start_and_records_every_screen(
    model: Model, paper_dir: Path, tmp_path: Path
) -> None:
    out = tmp_path / "g.h5"
    res = runner.invoke(
        app,
        [
            "synthesize", "--model", str(paper_dir / "model.yaml"), "--type", "mbc", "--seed", "0",
            "--workers", "1", "--set", "starts=8", "--set", "annealing.maxiter=40",
            "--set", "selection=lowest-J-screened", "--out", str(out), "--json",
        ],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    sc = summary["screen"]
    assert sc["chosen"]["passed"] and sc["passed"] >= 1
    assert set(sc["counts"]) <= set(SCREEN_OUTCOMES) and sum(sc["counts"].values()) == sc["screened"]
    assert summary["J"]["J"] >= sc["lowest_J"]["J"]
    assert "screen on the nonlinear plant from knee -23.6, hip 54 deg" in res.stderr
    # the default screen is looser than the other commands' rule, and says so
    assert sc["rule"] == "looser" and sc["accepted_failures"] == ["zmp_exit"]
    assert "rule: looser (screen.accept: viable, zmp_exit): viability, robustness and design count" in res.stderr
    with h5py.File(out) as fh:
        scr = fh["starts/screen"]
        assert scr["outcome"].shape == (8, 1) and scr["passed"].shape == (8,)
        passed, J = scr["passed"][()], fh["starts/J"][()]
        feasible = fh["starts/feasible"][()]
        assert fh["chosen"].attrs["screen_passed"]
        assert scr.attrs["outcome_names"].split(",") == list(SCREEN_OUTCOMES)
    # the choice is the lowest J among the feasible starts that pass
    assert summary["J"]["J"] == pytest.approx(J[passed & feasible].min())
    # and the same as the library call
    lib = synthesize(
        model,
        "mbc",
        from_mapping(
            SynthesisConfig, {"starts": 8, "annealing": {"maxiter": 40}, "selection": "lowest-J-screened"}, "<t>"
        ),
        seed=0,
    )
    assert lib.chosen_index == summary["chosen_start"]


def test_a_screen_without_a_balanced_start_is_refused_before_any_start_runs(model: Model) -> None:
    cfg = from_mapping(SynthesisConfig, {"starts": 2, "screen": {"knee_deg": [-60.0], "hip_deg": [-90.0]}}, "<t>")
    calls: list[int] = []
    with pytest.raises(ConfigError, match="has no balanced ankle angle"):
        synthesize(model, "mbc", cfg, progress=lambda done, total, best: calls.append(done))
    assert calls == []
