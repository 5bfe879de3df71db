"""``orthosis plan``: the plan of one start, its TVLQR gains, the numpy tracking law and plan.h5."""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
from fuzz_support import apply_h5_edits, byte_damage, damage, examples, h5_edit
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.linalg import solve_continuous_are
from typer.testing import CliRunner

import orthosis_cli
from orthosis_cli.cli.app import app
from orthosis_cli.config import from_mapping, load
from orthosis_cli.control.linearize import linear_plant
from orthosis_cli.control.lqr import lqr_gain, open_loop
from orthosis_cli.control.tracking import X_UPRIGHT, TrackingLaw
from orthosis_cli.errors import ArtefactError, ConfigError
from orthosis_cli.model import Model
from orthosis_cli.model.io import load_model
from orthosis_cli.model.plant import Plant, PlantOptions
from orthosis_cli.plan.artefact import PlanArtefact, read_plan
from orthosis_cli.plan.config import PlanConfig, TVLQRConfig
from orthosis_cli.plan.tvlqr import gains, linearisation, linearise, riccati_sweep, upright_lqr

runner = CliRunner()
LIMIT = 17.2


@pytest.fixture(scope="module")
def crouch(tmp_path_factory: pytest.TempPathFactory, paper_dir: Path) -> tuple[Path, dict[str, Any]]:
    """The Sect. 4.1 crouch planned by the command with the shipped config (the balanced ankle)."""
    out = tmp_path_factory.mktemp("plan") / "crouch.h5"
    args = ["plan", "--model", str(paper_dir / "model.yaml"), "--knee-deg", "-23.6", "--hip-deg", "54"]
    r = runner.invoke(app, [*args, "--config", str(paper_dir / "plan.yaml"), "--out", str(out), "--json"])
    assert r.exit_code == 0, r.output
    return out, json.loads(r.stdout)


@pytest.mark.slow
def test_planning_the_sect_4_1_crouch_gives_a_plan_within_the_limit_whose_replay_verifies(
    crouch: tuple[Path, dict[str, Any]],
) -> None:
    out, s = crouch
    assert out.exists()
    assert s["start_deg"][1:] == [-23.6, 54.0] and s["start_deg"][0] == pytest.approx(3.977, abs=1e-3)
    assert s["replay"]["verdict"] == "verified"
    # the tightest level has a plan here: its torques leave 2 Nm for the feedback
    assert s["margin_level"] == 1 and s["margins"]["torque_nm"] == 2.0
    assert s["peak_torque_nm"] <= LIMIT - s["margins"]["torque_nm"] + 1e-6
    assert s["replay"]["max_knee_deg"] < 2.0 - s["margins"]["knee_deg"] + 0.05
    assert s["iterations"] > 0 and s["solve_seconds"] > 0
    assert [a["level"] for a in s["attempts"]] == [1]


def _rk4_closed_loop(plant: Plant, law: TrackingLaw, x0: np.ndarray, duration: float, dt: float) -> np.ndarray:
    """A small RK4 of the law over Plant.accel, written here rather than taken from plan.track."""

    def f(t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[3:], plant.accel(x[:3], x[3:], law.at(t, x))])

    n = round(duration / dt)
    X = np.empty((n + 1, 6))
    X[0] = x0
    for k in range(n):
        t, x = k * dt, X[k]
        k1 = f(t, x)
        k2 = f(t + dt / 2, x + dt / 2 * k1)
        k3 = f(t + dt / 2, x + dt / 2 * k2)
        k4 = f(t + dt, x + dt * k3)
        X[k + 1] = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return X


@pytest.mark.slow
def test_tracking_the_crouch_plan_on_the_nominal_plant_stands_up_and_settles(
    crouch: tuple[Path, dict[str, Any]], model: Model
) -> None:
    out, s = crouch
    p = read_plan(out)
    plant = Plant(model, PlantOptions())  # the plan's plant: configs/paper/plan.yaml's is the default one
    law = p.law()
    dt, duration = 1e-3, PlanConfig().check.duration_s  # the command's own check: the horizon and 2 s
    X = _rk4_closed_loop(plant, law, p.start, duration, dt)
    t = np.arange(X.shape[0]) * dt
    U = law.at(t, X)
    zmp = model.zmp(X[:, :3], X[:, 3:], plant.accel(X[:, :3], X[:, 3:], U))
    a = model.params.assumptions
    assert np.all(np.isfinite(X))
    assert np.degrees(X[:, 1].max()) < 2.0  # the knee below 2 deg of hyperextension
    assert a.support_heel_m <= zmp.min() and zmp.max() <= a.support_toe_m
    assert np.abs(U).max() <= LIMIT
    final = np.degrees(np.abs(X[-1, :3] - X_UPRIGHT[:3]))
    assert final.max() < 2.0, final
    # and the command's own check (plan.track on the same law) says the same
    assert s["tracked"]["stood_up"] is True
    np.testing.assert_allclose(s["tracked"]["final_joint_error_deg"], final, atol=1e-6)
    assert s["tracked"]["peak_torque_nm"] == pytest.approx(np.abs(U).max(), abs=1e-6)


def test_the_riccati_gain_at_the_final_knot_is_the_upright_lqr_gain(model: Model) -> None:
    # a reference standing at upright: its final knot's B is the upright B, so K(T) = R^-1 B^T P_inf is
    # exactly the gain scipy's continuous-time LQR gives
    cfg = TVLQRConfig()
    Q, R, _, _ = cfg.weights()
    t = np.linspace(0.0, 0.5, 11)
    A, B = linearise(linearisation(model, PlantOptions()), np.tile(X_UPRIGHT, (t.size, 1)), np.zeros((t.size, 2)))
    K_inf, P_inf = upright_lqr(model, cfg, PlantOptions())
    Au, Bu = open_loop(linear_plant(model, "viscous"))
    P_scipy = solve_continuous_are(Au, Bu, Q, R)
    K_scipy = np.linalg.solve(R, Bu.T @ P_scipy)
    K = gains(B, riccati_sweep(t, A, B, Q, R, P_inf), R)
    assert np.abs(K[-1] - K_scipy).max() <= 1e-9 * np.abs(K_scipy).max()
    assert np.abs(K_inf - K_scipy).max() <= 1e-9 * np.abs(K_scipy).max()


def test_on_the_crouch_plan_the_final_gain_differs_from_the_upright_lqr_only_through_b(
    crouch: tuple[Path, dict[str, Any]], model: Model
) -> None:
    # K(T) = R^-1 B(x_ref(T))^T P_inf: the plan ends within 0.5 deg of upright, not at it, so its B
    # differs from the upright B by the mass matrix's change over that distance (why not 1e-9 here)
    p = read_plan(crouch[0])
    R = p.weights["R"]
    _, B = linearise(linearisation(model, PlantOptions()), p.x_ref[-1:], p.u_ref[-1:])
    np.testing.assert_allclose(p.K[-1], np.linalg.solve(R, B[0].T @ p.P_upright), rtol=1e-12, atol=1e-12)
    rel = np.abs(p.K[-1] - p.K_upright).max() / np.abs(p.K_upright).max()
    assert rel < 1e-3 and rel == pytest.approx(crouch[1]["final_gain_vs_upright_lqr"], rel=1e-9)


def test_a_stationary_reference_keeps_the_riccati_solution_at_the_care_solution(model: Model) -> None:
    # with A, B constant and P_T the CARE's solution of that A, B, P(t) is P_T at every knot: this pins
    # the sweep's ODE (its sign, its terms and its integration) against scipy's algebraic solution
    cfg = TVLQRConfig()
    Q, R, _, _ = cfg.weights()
    t = np.linspace(0.0, 2.0, 41)
    x = np.tile(X_UPRIGHT, (t.size, 1))
    A, B = linearise(linearisation(model, PlantOptions()), x, np.zeros((t.size, 2)))
    P_T = solve_continuous_are(A[0], B[0], Q, R)
    P = riccati_sweep(t, A, B, Q, R, P_T)
    assert np.abs(P - P_T).max() <= 1e-7 * np.abs(P_T).max()
    # from another terminal cost the sweep converges back to it (the ARE's stabilising solution)
    P2 = riccati_sweep(t, A, B, Q, R, 10.0 * P_T)
    assert np.abs(P2[0] - P_T).max() <= 1e-4 * np.abs(P_T).max()  # measured 1e-5 after 2 s


def test_the_linearisation_is_the_jacobian_of_the_numpy_plant_accel(model: Model) -> None:
    plant = Plant(model)
    J = linearisation(model, PlantOptions())
    rng = np.random.default_rng(7)
    # speeds away from the smoothed Coulomb and ankle-damping switches, where a difference quotient is exact enough
    x = X_UPRIGHT + rng.normal(0, [0.1, 0.3, 0.3, 0, 0, 0], (8, 6))
    x[:, 3:] = rng.choice([-1, 1], (8, 3)) * rng.uniform(1.0, 2.0, (8, 3))
    u = rng.normal(0, 6, (8, 2))
    A, B = linearise(J, x, u)

    def f(xx: np.ndarray, uu: np.ndarray) -> np.ndarray:
        return np.concatenate([xx[3:], plant.accel(xx[:3], xx[3:], uu)])

    h = 1e-6
    for k in range(8):
        Afd = np.stack([(f(x[k] + h * e, u[k]) - f(x[k] - h * e, u[k])) / (2 * h) for e in np.eye(6)], axis=1)
        Bfd = np.stack([(f(x[k], u[k] + h * e) - f(x[k], u[k] - h * e)) / (2 * h) for e in np.eye(2)], axis=1)
        np.testing.assert_allclose(A[k], Afd, rtol=1e-5, atol=1e-4 * np.abs(Afd).max())
        np.testing.assert_allclose(B[k], Bfd, rtol=1e-6, atol=1e-8)


def test_the_tracking_law_interpolates_its_tables_and_hands_over_to_the_upright_lqr() -> None:
    rng = np.random.default_rng(1)
    t = np.array([0.0, 0.125, 0.375, 0.625])  # dyadic: half-way between knots is exactly w = 1/2
    x_ref, u_ref, K = rng.normal(size=(4, 6)), rng.normal(size=(4, 2)), rng.normal(size=(4, 2, 6))
    K_inf = rng.normal(size=(2, 6))
    law = TrackingLaw.of(t, x_ref, u_ref, K, K_inf, 50.0)
    x = rng.normal(size=6)
    for i in range(4):  # at a knot: that knot's tables
        np.testing.assert_allclose(law.at(t[i], x), u_ref[i] + K[i] @ (x_ref[i] - x), rtol=1e-14, atol=1e-14)
    xr, ur, Kr = (0.5 * (a[1] + a[2]) for a in (x_ref, u_ref, K))  # half-way: every table linear in t
    np.testing.assert_allclose(law.at(0.25, x), ur + Kr @ (xr - x), rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(law.at(0.6250001, x), -K_inf @ (x - X_UPRIGHT), rtol=1e-14)
    np.testing.assert_allclose(law.at(-1.0, x), law.at(0.0, x), rtol=0)
    # saturation, and a batch of states and times gives each row's torque
    tight = TrackingLaw.of(t, x_ref, u_ref, 100 * K, K_inf, 1.5)
    assert np.abs(tight.at(0.2, x + 3)).max() == 1.5
    ts, xs = rng.uniform(-0.1, 1.0, 20), rng.normal(size=(20, 6))
    batch = law.at(ts, xs)
    np.testing.assert_array_equal(batch, np.stack([law.at(a, b) for a, b in zip(ts, xs, strict=True)]))


def test_the_plan_artefact_round_trips(crouch: tuple[Path, dict[str, Any]], model: Model) -> None:
    out, s = crouch
    p = orthosis_cli.load(out)
    assert isinstance(p, PlanArtefact)
    n = s["knots"]
    assert p.t.shape == (n,) and p.x_ref.shape == (n, 6) and p.u_ref.shape == (n, 2) and p.K.shape == (n, 2, 6)
    assert p.t[0] == 0.0 and p.horizon_s == pytest.approx(PlanConfig().duration_s)
    assert p.model_sha256 == model.digest()
    p.require_model(model, out)  # planned on this model: accepted
    assert p.start_deg == pytest.approx(s["start_deg"], abs=1e-12)
    assert p.margin_level == s["margin_level"] and p.margins == s["margins"]
    assert list(p.levels[p.margin_level - 1]) == list(s["margins"].values())
    assert p.levels.shape == (5, 4) and p.torque_limit_nm == LIMIT
    assert p.replay["passed"] and p.replay["max_knee_deg"] == s["replay"]["max_knee_deg"]
    assert p.check == s["tracked"]
    assert list(p.attempts["level"]) == [a["level"] for a in s["attempts"]]
    assert list(p.attempts["replay_defect_deg"]) == [a["replay_defect_deg"] for a in s["attempts"]]
    # the tables reproduce the optimum at its boundaries, and Q, R are the config's
    law = p.law()
    x_ref, _, _ = law.reference(p.optimum["t"])
    np.testing.assert_allclose(x_ref[:, :3], p.optimum["x"][:, :3], atol=math.radians(0.1))
    np.testing.assert_allclose(p.weights["Q"], np.array(PlanConfig().tvlqr.Q))
    np.testing.assert_allclose(p.weights["R"], np.eye(2))
    Kq, _ = lqr_gain(*open_loop(linear_plant(model)), p.weights["terminal_Q"], p.weights["terminal_R"])
    np.testing.assert_allclose(p.K_upright, Kq, rtol=1e-12)


def test_a_plan_for_another_model_is_refused_by_its_digest(
    crouch: tuple[Path, dict[str, Any]], paper_dir: Path
) -> None:
    other = load_model(paper_dir / "model.yaml", ["assumptions.supported_mass_kg=23"])
    with pytest.raises(ConfigError, match="planned on another model"):
        read_plan(crouch[0]).require_model(other, crouch[0])


def _edited(src: Path, dst: Path, edit: Any) -> Path:
    shutil.copy(src, dst)
    with h5py.File(dst, "r+") as fh:
        edit(fh)
    return dst


@pytest.mark.parametrize(
    ("edit", "what"),
    [
        (lambda fh: fh.__delitem__("K"), "lacks"),
        (lambda fh: (fh.__delitem__("K"), fh.create_dataset("K", data=np.zeros((3, 2, 6)))), "/K has shape"),
        (lambda fh: fh["t"].__setitem__(3, 0.0), "/t must start at 0 and increase"),
        (lambda fh: fh["x_ref"].__setitem__((4, 2), np.nan), "/x_ref holds values that are not finite"),
        (lambda fh: fh.attrs.__setitem__("margin_level", 9), "margin_level"),
        (lambda fh: fh.attrs.__setitem__("margin_level", 0), "margin_level"),
        (lambda fh: fh.attrs.__setitem__("model_sha256", "abc"), "model_sha256"),
        (lambda fh: fh.attrs.__setitem__("torque_limit_nm", -1.0), "torque_limit_nm"),
    ],
)
def test_an_edited_plan_artefact_is_refused_as_damaged(
    crouch: tuple[Path, dict[str, Any]], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, edit: Any, what: str
) -> None:
    monkeypatch.setenv("ORTHOSIS_IGNORE_SEAL", "1")  # an edit made on purpose: the layout check still stands
    f = _edited(crouch[0], tmp_path / "edited.h5", edit)
    with pytest.raises(ArtefactError, match=what) as exc:
        read_plan(f)
    assert exc.value.exit_code == 3


def test_a_damaged_plan_artefact_exits_3_with_one_line(crouch: tuple[Path, dict[str, Any]], tmp_path: Path) -> None:
    f = tmp_path / "damaged.h5"
    data = bytearray(crouch[0].read_bytes())
    data[len(data) // 2] ^= 0xFF
    f.write_bytes(bytes(data))
    with pytest.raises(ArtefactError, match="damaged"):
        read_plan(f)
    r = runner.invoke(app, ["info", str(f)])
    assert r.exit_code == 3 and len([ln for ln in r.output.splitlines() if ln.strip()]) == 1


@pytest.mark.parametrize(
    ("extra", "code", "needle"),
    [
        (["--initial-deg", "40,-23.6,54"], 2, "outside the model's range"),
        (["--knee-deg", "-90", "--hip-deg", "-90"], 5, "no balanced ankle angle"),
        (["--initial-deg", "0,5,0"], 2, "beyond the hyperextension threshold"),
        (["--initial-deg", "4,-23.6"], 2, "expected three angles"),
        (["--knee-deg", "-23.6"], 2, "give the start"),
        (["--initial-deg", "4,-23.6,54", "--knee-deg", "-23.6"], 2, "drop --knee-deg"),
        (["--knee-deg", "-23.6", "--hip-deg", "54", "--set", "duration_s=0"], 2, "duration_s"),
        (["--knee-deg", "-23.6", "--hip-deg", "54", "--set", "tvlqr.R=[[1.0,0.0],[0.0,-1.0]]"], 2, "tvlqr.R"),
        (["--knee-deg", "-23.6", "--hip-deg", "54", "--set", "tvlqr.Q=[[1.0]]"], 2, "tvlqr.Q"),
        (["--knee-deg", "-23.6", "--hip-deg", "54", "--set", "tvlqr.terminal_Q=[[0,0,0,0,0,0]]"], 2, "terminal_Q"),
    ],
)
def test_bad_input_is_one_line_and_a_non_zero_exit_before_any_work(
    paper_dir: Path, tmp_path: Path, extra: list[str], code: int, needle: str
) -> None:
    out = tmp_path / "p.h5"
    base = ["plan", "--model", str(paper_dir / "model.yaml"), "--config", str(paper_dir / "plan.yaml")]
    r = runner.invoke(app, [*base, *extra, "--out", str(out)])
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert r.exit_code == code, r.output
    assert len(lines) == 1 and lines[0].startswith("error:") and needle in lines[0], r.output
    assert not out.exists()


def _diag(*d: float) -> list[list[float]]:
    return [[float(v) if i == j else 0.0 for j in range(len(d))] for i, v in enumerate(d)]


def _cfg(**kw: Any) -> PlanConfig:
    return from_mapping(PlanConfig, kw)


@pytest.mark.parametrize(
    ("sets", "key"),
    [
        ({"duration_s": 0.0}, "duration_s"),
        ({"tvlqr": {"Q": _diag(1, 1, 1, 1, 1, -2)}}, "tvlqr.Q: must be positive definite"),
        (
            {"tvlqr": {"Q": [[*r[:1], 0.5, *r[2:]] if i == 0 else r for i, r in enumerate(_diag(*[1] * 6))]}},
            "symmetric",
        ),
        ({"tvlqr": {"R": [[1.0, 2.0], [2.0, 1.0]]}}, "tvlqr.R"),
        ({"tvlqr": {"knot_dt_s": 0.007}}, "tvlqr.knot_dt_s"),
        ({"margins": [{"knee_deg": 0.5}, {"knee_deg": 1.0}]}, "margins[1].knee_deg"),
        ({"margins": [{"torque_nm": 17.2}]}, "margins[0].torque_nm"),
        ({"margins": [{"band_deg": 2.0}]}, "margins[0].band_deg"),
        ({"margins": []}, "margins"),
        ({"margins": [{"zmp_m": -0.001}]}, "margins[0].zmp_m"),
    ],
)
def test_bad_plan_configs_are_refused_naming_the_key(sets: dict[str, Any], key: str) -> None:
    with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")):
        _cfg(**sets)


def test_the_shipped_plan_config_is_the_default(paper_dir: Path) -> None:
    assert load(PlanConfig, paper_dir / "plan.yaml") == PlanConfig()


@pytest.mark.slow
def test_tracking_a_plan_that_swings_its_torques_in_the_first_interval_keeps_the_plans_zmp(model: Model) -> None:
    # knee -7.5, hip -10 deg: its plan (savable's back-off, level 4 of the shipped config) swings the hip
    # from -17.2 to +17.2 Nm within 10 ms.  On 5 ms knots the tables' speeds missed the collocation's
    # curve by 5-10 deg/s in the first interval, and the feedback on that error pushed the tracked ZMP
    # to 110.6 mm, past the 110 mm toe, where the plan's replay reaches 108.8 mm
    from orthosis_cli.plan import track, trajectory, tvlqr

    shipped = PlanConfig()
    cfg = from_mapping(PlanConfig, {"margins": [dataclasses.asdict(shipped.margins[3])]})
    x0 = trajectory.start_state(model, -7.5, -10.0)
    p, tr = trajectory.plan(model, cfg, x0)
    g = tvlqr.tvlqr(model, cfg, tr, p.solution)
    law = TrackingLaw.of(g.t, g.x_ref, g.u_ref, g.K, g.K_upright, cfg.torque_limit_nm)
    run = track.track(Plant(model, cfg.plant), law, x0, cfg.check.duration_s, cfg.check.dt_s, cfg.thresholds)
    a = model.params.assumptions
    assert p.replay.zmp_max_m <= a.support_toe_m  # the plan itself stays inside
    assert run.stood_up, run.summary()
    assert run.metrics.zmp_max_m <= p.replay.zmp_max_m + 0.5e-3


@pytest.mark.slow
def test_a_start_no_level_can_plan_exits_6_naming_each_level_tried(paper_dir: Path, tmp_path: Path) -> None:
    # a deep crouch with 2 Nm: nothing holds the knee; tight first, then the loosest, and no more
    out = tmp_path / "p.h5"
    sets = ["torque_limit_nm=2.0", "duration_s=1.0", "collocation.intervals=10", "tvlqr.knot_dt_s=0.01"]
    sets += ["margins=[{knee_deg: 0.5, torque_nm: 0.5}, {knee_deg: 0.2}, {}]"]
    args = ["plan", "--model", str(paper_dir / "model.yaml"), "--knee-deg", "-25", "--hip-deg", "40"]
    r = runner.invoke(app, [*args, *(a for s in sets for a in ("--set", s)), "--out", str(out)])
    assert r.exit_code == 6, r.output
    err = r.output.splitlines()[-1]
    assert err.startswith("error: no plan from the start") and "level 1:" in err and "level 3:" in err
    assert "level 2:" not in err  # the loosest level has no plan: the levels between are not tried
    assert not out.exists()


_DATASETS = ["t", "x_ref", "u_ref", "K", "upright/K", "upright/P", "weights/Q", "weights/R", "start", "optimum/t"]
_DATASETS += ["optimum/x", "margins/levels", "attempts/level", "attempts/replay_defect_deg"]
_ATTRS = ["margin_level", "model_sha256", "torque_limit_nm", "start_deg", "horizon_s", "kind", "schema_version"]


@settings(max_examples=examples(25), deadline=None, suppress_health_check=list(HealthCheck), database=None)
@given(data=st.data())
def test_an_edited_or_damaged_plan_is_read_or_refused_with_exit_3(
    crouch: tuple[Path, dict[str, Any]], tmp_path_factory: pytest.TempPathFactory, data: st.DataObject
) -> None:
    # what a reader must never do with a bad file: raise anything but its exit-3 error (or crash on it later)
    f = tmp_path_factory.mktemp("fuzz") / "plan.h5"
    shutil.copy(crouch[0], f)
    if data.draw(st.booleans()):
        apply_h5_edits(f, data.draw(h5_edit(_DATASETS, _ATTRS)))
    else:
        f.write_bytes(damage(f.read_bytes(), data.draw(byte_damage(f.stat().st_size))))
    try:
        p = read_plan(f)
    except ArtefactError as exc:
        assert exc.exit_code == 3 and "\n" not in str(exc)
        return
    u = p.law().at(np.linspace(-0.1, p.horizon_s + 0.1, 7), np.tile(p.start, (7, 1)))
    assert u.shape == (7, 2) and np.all(np.abs(u) <= p.torque_limit_nm)


def test_reading_a_plan_and_running_its_law_need_no_casadi(crouch: tuple[Path, dict[str, Any]]) -> None:
    # a controller that tracks plans (the compiled engine's, the rig's) reads them without the optimiser
    import subprocess
    import sys

    code = (
        "import sys, numpy as np\n"
        "from orthosis_cli.plan.artefact import read_plan\n"
        f"p = read_plan({str(crouch[0])!r})\n"
        "p.law().at(1.0, p.start)\n"
        "assert 'casadi' not in sys.modules, 'casadi imported'\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_a_solve_within_its_iteration_limit_is_the_unlimited_solve_bit_for_bit(model: Model) -> None:
    from orthosis_cli.savable.transcription import Transcription
    from orthosis_cli.sim.viability import initial_states

    cfg = _cfg(duration_s=1.0, collocation={"intervals": 10}, torque_limit_nm=17.2).savable()
    tr = Transcription(model, cfg)
    x0 = initial_states(model, np.array([-5.0]), np.array([10.0]))[0]
    full = tr.solve(x0)
    assert full.status == "Solve_Succeeded" and full.iterations < cfg.solver.max_iter
    within = tr.solve(x0, max_iter=full.iterations + 1)
    assert within.status == full.status and within.iterations == full.iterations
    assert np.array_equal(within.w, full.w)
    cut = tr.solve(x0, max_iter=2)
    assert cut.status == "Maximum_Iterations_Exceeded" and cut.iterations == 2
    # and the config's own solver is untouched by the others
    assert np.array_equal(tr.solve(x0).w, full.w)


@pytest.mark.slow
def test_every_margin_level_but_the_last_stops_at_margin_max_iter(model: Model) -> None:
    from orthosis_cli.errors import SynthesisError
    from orthosis_cli.plan import trajectory
    from orthosis_cli.sim.viability import initial_states

    # a deep crouch with 2 Nm has no plan: level 1 is cut at 3 iterations, the last (savable's own) is not
    cfg = _cfg(
        torque_limit_nm=2.0,
        duration_s=1.0,
        collocation={"intervals": 10},
        margins=[{"knee_deg": 0.5, "torque_nm": 0.5}, {}],
        solver={"margin_max_iter": 3},
    )
    lines: list[str] = []
    x0 = initial_states(model, np.array([-25.0]), np.array([40.0]))[0]
    with pytest.raises(SynthesisError):
        trajectory.plan(model, cfg, x0, notify=lines.append)
    first, last = lines
    assert "level 1/2" in first and "Maximum_Iterations_Exceeded, 3 iterations" in first
    assert "level 2/2" in last and "Maximum_Iterations_Exceeded, 3 iterations" not in last


def test_margin_max_iter_beyond_max_iter_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"solver\.margin_max_iter: must be null or from 1 to max_iter \(3000\)"):
        _cfg(solver={"margin_max_iter": 5000})
