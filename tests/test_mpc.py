"""Nonlinear MPC (``type: mpc``): its prediction model, its real-time iteration, and the runs it drives."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import casadi as ca
import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from orthosis_cli.cli.app import app
from orthosis_cli.config import load
from orthosis_cli.control.controllers import load_controller, read_spec
from orthosis_cli.control.mpc import MPCLaw, MPCParams
from orthosis_cli.errors import ConfigError, RigError
from orthosis_cli.model import Model
from orthosis_cli.model.plant import Plant
from orthosis_cli.sim.simulate import SimulateConfig, simulate

runner = CliRunner()


@pytest.fixture(scope="module")
def params(paper_dir: Path) -> MPCParams:
    spec = read_spec(paper_dir / "mpc.yaml")
    assert isinstance(spec.params, MPCParams)
    return spec.params


@pytest.fixture(scope="module")
def law(model: Model, params: MPCParams) -> MPCLaw:
    return MPCLaw(model, params)


def test_the_prediction_model_is_plant_accel_at_random_states(law: MPCLaw, model: Model, params: MPCParams) -> None:
    rng = np.random.default_rng(25)
    plant = Plant(model, params.plant)
    for _ in range(20):
        q = np.array([math.pi / 2, 0.0, 0.0]) + rng.uniform(-0.6, 0.6, 3)
        qd, u = rng.uniform(-3.0, 3.0, 3), rng.uniform(-17.2, 17.2, 2)
        predicted = np.asarray(law.rti.xdot(np.concatenate([q, qd]), u)).ravel()
        np.testing.assert_allclose(predicted[:3], qd, rtol=0, atol=0)
        np.testing.assert_allclose(predicted[3:], plant.accel(q, qd, u), rtol=1e-12, atol=1e-12)


def test_the_compiled_linearisation_equals_casadis_own_evaluation(model: Model, params: MPCParams) -> None:
    vm = MPCLaw(model, dataclasses.replace(params, solver=dataclasses.replace(params.solver, compile=False)))
    c = MPCLaw(model, params)
    z = c.rti.initial(np.array([1.6, -0.3, 0.8, 0.2, -0.5, 0.9])) + np.random.default_rng(1).normal(0, 0.05, c.rti.nz)
    for a, b in zip(vm.rti.lin(z), c.rti.lin(z), strict=True):
        assert a.sparsity() == b.sparsity()
        np.testing.assert_allclose(np.asarray(ca.densify(a)), np.asarray(ca.densify(b)), rtol=1e-13, atol=1e-13)


def test_the_shift_moves_each_stage_one_interval_on_and_repeats_the_last(law: MPCLaw) -> None:
    rti = law.rti
    z = np.arange(rti.nz, dtype=float)
    s = rti.shift(z)
    assert s.shape == z.shape
    np.testing.assert_array_equal(s[: rti.nz - 12], z[12:])  # stage k takes stage k+1 (12 values a stage)
    np.testing.assert_array_equal(s[-12:-6], z[-12:-6])  # the last stage's controls repeated
    np.testing.assert_array_equal(s[-6:], z[-6:])  # and the end node


def test_from_the_crouch_the_mpc_stands_up_within_the_limits(law: MPCLaw, model: Model, paper_dir: Path) -> None:
    cfg = load(SimulateConfig, paper_dir / "simulate.yaml")
    traj = simulate(model, law, cfg)
    m = traj.metrics
    assert m.settling_time_s is not None and m.settling_time_s < 2.0
    assert m.peak_torque_nm <= 17.2 + 1e-9
    # at every sample: the knee below the hyperextension threshold, the ZMP inside the support region
    assert np.degrees(traj.q[:, 1]).max() < 2.0
    heel, toe = traj.support
    assert traj.zmp.min() > heel and traj.zmp.max() < toe
    assert not (m.hyperextended or m.zmp_exit or m.destabilised)
    t = law.timing()
    assert t["solves"] == 500 and t["solve_fallbacks"] == 0  # one a period of the 5 s


def test_the_torque_is_held_between_periods_and_replanned_at_each(law: MPCLaw, model: Model) -> None:
    law.reset()
    q, qd = np.array([1.64, -0.41, 0.94]), np.zeros(3)
    u0 = law.torques(q, qd, t=0.0)
    held = law.torques(q + 0.05, qd + 0.3, t=0.008)  # another state, the same period
    np.testing.assert_array_equal(held, u0)
    assert len(law.solves) == 1
    law.torques(q + 0.05, qd + 0.3, t=0.010)
    assert len(law.solves) == 2 and law.solves[-1].t == pytest.approx(0.010)


def test_a_failed_qp_falls_back_to_the_upright_lqr_and_is_counted(model: Model, params: MPCParams) -> None:
    starved = MPCLaw(model, dataclasses.replace(params, solver=dataclasses.replace(params.solver, max_iter=1)))
    x = np.array([1.64, -0.41, 0.94, 0.0, 0.0, 0.0])
    u = starved.torques(x[:3], x[3:], t=0.0)
    assert starved.timing()["solve_fallbacks"] == 1
    lqr = np.clip(-starved.K_upright @ (x - np.array([math.pi / 2, 0, 0, 0, 0, 0])), -17.2, 17.2)
    np.testing.assert_allclose(u, lqr, rtol=1e-12)


def test_a_solve_longer_than_the_period_is_an_overrun_and_with_fault_an_error(model: Model, params: MPCParams) -> None:
    # a 10 us period: no solve fits in it
    fast = dataclasses.replace(params, period_s=1e-5, interval_s=2e-5)
    counted = MPCLaw(model, fast)
    counted.torques(np.array([1.64, -0.41, 0.94]), np.zeros(3), t=0.0)
    assert counted.timing()["solve_overruns"] == 1
    faulting = MPCLaw(model, dataclasses.replace(fast, overrun="fault"))
    with pytest.raises(RigError, match=r"longer than the period of 0.01 ms \(overrun: fault\)"):
        faulting.torques(np.array([1.64, -0.41, 0.94]), np.zeros(3), t=0.0)


def test_a_period_that_does_not_divide_the_interval_is_refused_naming_the_key(tmp_path: Path) -> None:
    bad = tmp_path / "mpc.yaml"
    bad.write_text("type: mpc\nmpc:\n  interval_s: 0.02\n  period_s: 0.015\n")
    with pytest.raises(ConfigError, match=r"mpc.period_s: must divide interval_s 0.02"):
        read_spec(bad)


def test_simulate_json_gives_the_solve_time_distribution_and_the_artefact_keeps_each_solve(
    paper_dir: Path, tmp_path: Path
) -> None:
    out = tmp_path / "mpc.h5"
    args = ["simulate", "--model", str(paper_dir / "model.yaml"), "--controller", str(paper_dir / "mpc.yaml")]
    r = runner.invoke(app, [*args, "--set", "duration_s=1.0", "--out", str(out), "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["solves"] == 100 and d["period_ms"] == 10.0
    assert 0 < d["solve_median_ms"] <= d["solve_p99_ms"] <= d["solve_worst_ms"]
    with h5py.File(out) as fh:
        sec = fh["solves/seconds"][()]
        assert sec.shape == (100,) and np.all(fh["solves/ok"][()])
        assert np.median(sec) * 1e3 == pytest.approx(d["solve_median_ms"], rel=1e-12)


def test_robustness_runs_the_mpc_period_by_period_the_same_on_one_and_two_workers(
    paper_dir: Path, tmp_path: Path
) -> None:
    from orthosis_cli.sim.robustness_store import read_shard

    sets = ["--set", "only=[lag,delay]", "--set", "criteria.lag.levels=2", "--set", "criteria.delay.levels=2"]
    sets += ["--set", "duration_s=2.0"]
    results = []
    for workers in ("1", "2"):
        out = tmp_path / f"rob{workers}.h5"
        args = ["robustness", "--model", str(paper_dir / "model.yaml"), "--controller", str(paper_dir / "mpc.yaml")]
        r = runner.invoke(app, [*args, *sets, "--workers", workers, "--out", str(out), "--json"])
        assert r.exit_code == 0, r.output
        results.append((json.loads(r.stdout), read_shard(out)))
    (s1, r1), (s2, r2) = results
    assert s1["criteria"] == s2["criteria"]
    np.testing.assert_array_equal(r1.raw[np.argsort(r1.index)], r2.raw[np.argsort(r2.index)])
    # the unperturbed levels (no lag, no delay) are the crouch, which the MPC stands up within 2 s
    assert s1["criteria"]["lag"]["success"][0] == 1.0 and s1["criteria"]["delay"]["success"][0] == 1.0


def test_shards_of_an_mpc_robustness_run_merge_into_the_whole_runs_scores(paper_dir: Path, tmp_path: Path) -> None:
    sets = ["--set", "only=[lag,delay]", "--set", "criteria.lag.levels=9", "--set", "criteria.delay.levels=9"]
    sets += ["--set", "duration_s=1.0"]
    args = ["robustness", "--model", str(paper_dir / "model.yaml"), "--controller", str(paper_dir / "mpc.yaml")]
    for shard in ("1/2", "2/2", None):  # 18 runs: 3 chunks of at most 8
        out = tmp_path / ("whole.h5" if shard is None else f"s{shard[0]}.h5")
        r = runner.invoke(app, [*args, *sets, *(["--shard", shard] if shard else []), "--out", str(out), "--json"])
        assert r.exit_code == 0, r.output
    whole = json.loads(r.stdout)
    r = runner.invoke(app, ["merge", str(tmp_path / "s1.h5"), str(tmp_path / "s2.h5"), "--out", str(tmp_path / "m.h5")])
    assert r.exit_code == 0, r.output
    from orthosis_cli.sim.robustness_store import read

    merged = read(tmp_path / "m.h5").as_scores()
    assert merged == {**{c: d["score"] for c, d in whole["criteria"].items()}, "overall": whole["overall_score"]}


def test_the_report_puts_the_mpc_beside_the_compared_controllers_and_says_when_its_sweeps_are_coarser(
    paper_dir: Path, tmp_path: Path
) -> None:
    from orthosis_cli.report.robustness import section_robustness

    sets = ["--set", "only=[lag,delay]", "--set", "criteria.delay.levels=2", "--set", "duration_s=2.0"]
    for name, controller, levels in (("mpc", "mpc.yaml", "2"), ("paper_lqr", "lqr.yaml", "3")):
        args = ["robustness", "--model", str(paper_dir / "model.yaml"), "--controller", str(paper_dir / controller)]
        args += [*sets, "--set", f"criteria.lag.levels={levels}", "--out", str(tmp_path / f"rob_{name}.h5"), "--json"]
        r = runner.invoke(app, args)
        assert r.exit_code == 0, r.output
        (tmp_path / f"rob_{name}.json").write_text(r.stdout)
    mpc = json.loads((tmp_path / "rob_mpc.json").read_text())
    text = "\n".join(section_robustness(tmp_path))
    row = next(line for line in text.splitlines() if line.startswith("| mpc |"))
    assert f"| {100 * mpc['overall_score']:.0f}% | - |" in row
    assert "coarser than the others' (runs per criterion, the MPC's against theirs: lag 2/3, delay 2/2)" in text


def test_a_design_refuses_an_mpc_candidate_with_one_line(law: MPCLaw) -> None:
    from orthosis_cli.sim import kernel

    with pytest.raises(ConfigError, match="the compiled engine of a design's candidates cannot"):
        kernel.pack_controller(law)


class _Held:
    """A sampled law that holds one torque and keeps what it was shown."""

    name, period_s, torque_limit_nm = "held", 0.01, 17.2

    def __init__(self, u: np.ndarray) -> None:
        self.u, self.seen = u, []

    def torques(self, q: np.ndarray, qd: np.ndarray, z: object, t: float) -> np.ndarray:
        self.seen.append((t, np.concatenate([q, qd])))
        return self.u


def test_a_sampled_run_continues_the_engines_noise_pushes_and_lag_from_period_to_period(model: Model) -> None:
    from orthosis_cli.sim import kernel, sampled
    from orthosis_cli.sim.viability import initial_states

    p = kernel.pack_plant(Plant(model))
    x = initial_states(model, np.array([-23.6]), np.array([54.0]))[0]
    u = np.array([-9.0, 12.5])
    r = kernel.perturbation(seed=7, noise_u_nm=0.5, lag=0.3, pushes=((1, 0.0234, 0.05, 3.0), (2, 0.101, 0.02, -2.0)))
    whole = kernel.run_trajectory(x, p, sampled.held(u, 17.2), 1e-3, 250, 1, r)
    periods = sampled.run(_Held(u), p, x, 1e-3, 250, None, r)
    np.testing.assert_allclose(periods, whole, rtol=0, atol=1e-12)
    assert not np.allclose(whole, kernel.run_trajectory(x, p, sampled.held(u, 17.2), 1e-3, 250, 1))


def test_the_noise_a_sampled_law_is_shown_is_the_engines_own_draw(model: Model) -> None:
    from orthosis_cli.sim import kernel, sampled
    from orthosis_cli.sim.viability import initial_states

    p = kernel.pack_plant(Plant(model))
    x = initial_states(model, np.array([-23.6]), np.array([54.0]))[0]
    r = kernel.perturbation(seed=11, noise_u_nm=0.7)
    rec = kernel.run_trajectory(x, p, sampled.held(np.zeros(2), 17.2), 1e-3, 40, 1, r)
    drawn = np.array([kernel.noise(r, k)[6:8] for k in range(41)])
    np.testing.assert_allclose(rec[:, 10:12], drawn, rtol=0, atol=1e-15)
    # the state's channels: a delayed view plus this step's draw, as the engine's measurement is
    r = kernel.perturbation(seed=2, noise_q_rad=0.01, noise_qd_rad_s=0.1, delay_steps=3)
    law = _Held(np.array([-9.0, 12.5]))
    rec = sampled.run(law, p, x, 1e-3, 40, None, r)
    for t, seen in law.seen:
        k = round(t / 1e-3)
        np.testing.assert_allclose(seen, rec[max(k - 3, 0), :6] + kernel.noise(r, k)[:6], rtol=0, atol=1e-15)
    assert [round(t / 1e-3) for t, _ in law.seen] == [0, 10, 20, 30]


def test_a_viability_map_of_the_mpc_judges_each_cell_as_its_simulation_and_threads_agree(
    law: MPCLaw, model: Model, paper_dir: Path, tmp_path: Path
) -> None:
    from orthosis_cli.sim.viability_store import read_map

    grid = ["--set", "grid.knee_deg=[-23.6,-23.6]", "--set", "grid.hip_deg=[0.0,54.0]", "--set", "grid.knee_points=1"]
    grid += ["--set", "grid.hip_points=2", "--set", "chunk_cells=1", "--set", "judging.stop_at_first_failure=true"]
    maps = []
    for workers in ("1", "2"):  # two threads: each chunk its own solver memory
        out = tmp_path / f"map{workers}.h5"
        args = ["viability", "--model", str(paper_dir / "model.yaml"), "--controller", str(paper_dir / "mpc.yaml")]
        r = runner.invoke(app, [*args, *grid, "--workers", workers, "--out", str(out)])
        assert r.exit_code == 0, r.output
        maps.append(read_map(out))
    np.testing.assert_array_equal(maps[0].outcome, maps[1].outcome)
    np.testing.assert_array_equal(maps[0].maps["settling_time_s"], maps[1].maps["settling_time_s"])
    # the crouch (hip 54) is viable and settles where its simulation does
    cfg = load(SimulateConfig, paper_dir / "simulate.yaml", ["integrator.sample_rate_hz=1000"])
    traj = simulate(model, law, cfg)
    assert maps[0].outcome[1, 0] == 0
    assert maps[0].maps["settling_time_s"][1, 0] == pytest.approx(traj.metrics.settling_time_s, abs=1.5e-3)


def test_the_sampled_loop_is_rk4_on_plant_accel_with_the_held_torques(law: MPCLaw, model: Model) -> None:
    from orthosis_cli.sim import kernel, sampled
    from orthosis_cli.sim.viability import initial_states

    plant = Plant(model)
    x = initial_states(model, np.array([-23.6]), np.array([54.0]))[0]
    rec = sampled.run(law, kernel.pack_plant(plant), x, 1e-3, 300)
    U = rec[:, 17:19]  # the commands held over each step

    def f(s: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.concatenate([s[3:], plant.accel(s[:3], s[3:], u)])

    X, h = [x.copy()], 1e-3
    for k in range(300):
        k1 = f(x, U[k])
        k2 = f(x + h / 2 * k1, U[k])
        k3 = f(x + h / 2 * k2, U[k])
        k4 = f(x + h * k3, U[k])
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        X.append(x.copy())
    np.testing.assert_allclose(rec[:, :6], np.array(X), rtol=0, atol=1e-10)
    # the torque changes only at the 10 ms re-plans
    steps = np.nonzero(np.any(np.abs(np.diff(U, axis=0)) > 1e-9, axis=1))[0] + 1
    assert set(steps) <= set(range(10, 301, 10)) and len(steps) > 20


def test_the_rig_host_runs_the_mpc_with_every_default_non_ideality_without_a_fault(
    model: Model, paper_dir: Path, tmp_path: Path
) -> None:
    from orthosis_cli.rig.config import load_rig_configs
    from orthosis_cli.rig.run import RigRunSpec, run_rig

    cfg, truth = load_rig_configs(None, None, [], None)
    law = load_controller(paper_dir / "mpc.yaml", model)
    summary = run_rig(model, law, RigRunSpec("crouch-to-stand"), cfg, truth, tmp_path / "rig.h5")
    assert summary["faults"] == [] and summary["device_state"] == "ready"  # disabled at the end, not faulted
    assert summary["device"]["deadline_misses"] == 0
    st = summary["solve_time"]
    # the legs report the same state (rigid coupling): one solve a 10 ms period for both
    assert st["solve_fallbacks"] == 0 and st["solves"] > 250
    m = summary["metrics"]["truth_left"]
    assert m["settling_time_s"] is not None and not m["hyperextended"]


def test_an_asynchronous_law_applies_the_solve_from_the_state_predicted_a_period_before(
    model: Model, params: MPCParams
) -> None:
    from orthosis_cli.sim import kernel, sampled
    from orthosis_cli.sim.viability import initial_states

    law = MPCLaw(model, dataclasses.replace(params, asynchronous=True))
    x = initial_states(model, np.array([-23.6]), np.array([54.0]))[0]
    rec = sampled.run(law, kernel.pack_plant(Plant(model)), x, 1e-3, 200)
    # the same answers from a synchronous law solving each re-plan from the state predicted to it
    sync = MPCLaw(model, params)
    u = sync._replan(0, rec[0, :6][None], 0.0)[0]
    for k in range(1, 20):
        np.testing.assert_allclose(rec[10 * (k - 1), 17:19], u, rtol=0, atol=1e-12)
        ahead = law._predict(rec[10 * (k - 1), :6], u)
        u = sync._replan(k, ahead[None], k * 0.01)[0]
    assert len(law.solves) >= 19 and all(s.ok for s in law.solves)


def test_the_rig_host_runs_an_asynchronous_mpc_without_a_fault_or_a_missed_period(
    model: Model, params: MPCParams, tmp_path: Path
) -> None:
    from orthosis_cli.rig.config import load_rig_configs
    from orthosis_cli.rig.run import RigRunSpec, run_rig

    cfg, truth = load_rig_configs(None, None, ["experiments.crouch_to_stand.duration_s=2.0"], None)
    law = MPCLaw(model, dataclasses.replace(params, asynchronous=True))
    summary = run_rig(model, law, RigRunSpec("crouch-to-stand"), cfg, truth, tmp_path / "rig.h5")
    assert summary["faults"] == [] and summary["device"]["missed_command_periods"] == 0
    st = summary["solve_time"]
    assert st["solve_fallbacks"] == 0 and st["solves"] > 150 and "solve_late" in st
    assert summary["metrics"]["truth_left"]["settling_time_s"] is not None


def test_the_report_quotes_the_crouch_and_leaves_out_the_solve_times_of_a_reproducible_run(
    paper_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from orthosis_cli.report.mpc import section_mpc

    args = ["simulate", "--model", str(paper_dir / "model.yaml"), "--controller", str(paper_dir / "mpc.yaml")]
    r = runner.invoke(app, [*args, "--set", "duration_s=1.0", "--out", str(tmp_path / "mpc_sim.h5"), "--json"])
    assert r.exit_code == 0, r.output
    (tmp_path / "mpc_sim.json").write_text(r.stdout)
    d = json.loads(r.stdout)
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    text = "\n".join(section_mpc(tmp_path))
    assert f"settled at {d['settling_time_s']:.2f} s" in text
    assert f"median {d['solve_median_ms']:.2f} ms" in text and "fallbacks to the upright LQR: 0" in text
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    text = "\n".join(section_mpc(tmp_path))
    assert "100 solves (their times not recorded" in text and " ms, 99th" not in text


def test_more_sqp_iterations_a_period_bring_the_first_torque_to_the_converged_one(
    model: Model, params: MPCParams
) -> None:
    def first(n: int) -> np.ndarray:
        sv = dataclasses.replace(params.solver, sqp_iterations=n, sqp_step_tol=1e-12)
        return MPCLaw(model, dataclasses.replace(params, solver=sv)).torques(np.array([1.64, -0.41, 0.94]), np.zeros(3))

    converged = first(30)
    assert np.abs(first(3) - converged).max() < np.abs(first(1) - converged).max()


def test_every_controller_module_imports_first_in_a_fresh_interpreter() -> None:
    # controllers.py registers the kinds beyond the paper's by importing their modules at its end: a module
    # that one of them imports at its top, imported first, must not meet a partly initialised controllers
    import subprocess
    import sys

    control = Path(__file__).resolve().parent.parent / "orthosis_cli" / "control"
    names = sorted(p.stem for p in control.glob("*.py") if p.stem != "__init__")
    assert {"controllers", "mpc", "rti", "tracking", "linearize"} <= set(names)
    code = "import importlib, sys\nfor n in sys.argv[1:]:\n    importlib.import_module('orthosis_cli.control.' + n)\n"
    for name in names:
        r = subprocess.run([sys.executable, "-c", code, name], capture_output=True, text=True)
        assert r.returncode == 0, f"{name}: {r.stderr.strip().splitlines()[-1]}"
