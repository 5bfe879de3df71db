"""Viability engine vs per-cell ``solve_ivp``: cost per cell, agreement, scaling.

Run: ``.venv/bin/python benchmarks/bench_viability.py [--quick]``

Both sides integrate the same closed loop from the same balanced initial
conditions of the default grid's region (configs/paper, MBC of Eq. 22, full
friction, 5 s):

* baseline: ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-6, atol 1e-8) cell by
  cell on the project's own right-hand side, ``Plant.accel`` +
  ``controller.torques`` (numpy), then the metrics.  It costs about a second per
  cell, so it runs on a subset of cells (``--baseline-cells``, default 24).
* engine: :func:`orthosis_cli.sim.viability.compute_cells` (compiled RK4, 1 ms,
  early stop), in this process.

It also checks the engine's classifications on the full 21 x 21 grid against
per-cell DOP853 at rtol 1e-10 (both controllers; skipped with ``--quick``), and
measures scaling 21x21 -> 81x81 and 1 -> 2 worker processes.  Timings are
medians of repeats; the machine's other load is not controlled.
"""

from __future__ import annotations

from orthosis_cli.parallel import single_threaded_blas

single_threaded_blas()  # as the CLI does, before numpy loads

import argparse
import os
import statistics
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from orthosis_cli.api import load_model
from orthosis_cli.artefacts import VIABILITY_KIND, Provenance
from orthosis_cli.config import dump_yaml
from orthosis_cli.control.controllers import load_controller, read_spec, spec_to_mapping
from orthosis_cli.model.plant import Plant
from orthosis_cli.parallel import LocalExecutor, SerialExecutor
from orthosis_cli.sim import integrate
from orthosis_cli.sim import viability as vb
from orthosis_cli.sim import viability_store as vs
from orthosis_cli.sim.metrics import compute

PAPER = Path(__file__).resolve().parent.parent / "configs" / "paper"


def grid(cfg: vb.ViabilityConfig, n: int) -> tuple[vb.ViabilityConfig, np.ndarray, np.ndarray]:
    c = replace(cfg, grid=replace(cfg.grid, knee_points=n, hip_points=n))
    k, h = c.grid.axes()
    K, H = np.meshgrid(k, h)
    return c, K.ravel(), H.ravel()


def baseline(model, ctl, cfg, knee, hip):  # type: ignore[no-untyped-def]
    """solve_ivp RK45 (1e-6, 1e-8) on Plant.accel + controller.torques, one cell at a time."""
    from scipy.integrate import solve_ivp

    loop = integrate.ClosedLoop(Plant(model, cfg.plant), ctl)
    X0 = vb.initial_states(model, knee, hip)
    t = np.arange(cfg.n_steps + 1) * cfg.engine.dt_s
    a = model.params.assumptions
    costs, integ_costs, cpu, outcomes = [], [], [], []
    th = cfg.thresholds
    for x0 in X0:
        c0 = time.process_time()
        t0 = time.perf_counter()
        sol = solve_ivp(loop.rhs, (0.0, t[-1]), x0, method="RK45", t_eval=t, rtol=1e-6, atol=1e-8)
        t1 = time.perf_counter()
        X = sol.y.T
        out = loop.outputs(X)
        m = compute(t, X[:, :3], out["u"][:, 1:], out["zmp"], (a.support_heel_m, a.support_toe_m), th)
        h, z, d = bool(m["hyperextended"]), bool(m["zmp_exit"]), bool(m["destabilised"])
        outcomes.append(vb.DESTABILISED if d else vb.BOTH if h and z else vb.HYPER if h else vb.ZMP_EXIT if z else 0)
        t2 = time.perf_counter()
        cpu.append(time.process_time() - c0)
        integ_costs.append(t1 - t0)
        costs.append(t2 - t0)
    return np.array(costs), np.array(integ_costs), np.array(cpu), np.array(outcomes, dtype=np.int8)


def engine_cost(model, ctl, cfg, knee, hip, repeats: int = 3):  # type: ignore[no-untyped-def]
    times, cpu = [], []
    res = None
    for _ in range(repeats):
        c0 = time.process_time()
        t0 = time.perf_counter()
        res = vb.compute_cells(model, ctl, cfg, knee, hip)
        times.append((time.perf_counter() - t0) / knee.size)
        cpu.append((time.process_time() - c0) / knee.size)
    return statistics.median(times), statistics.median(cpu), res


def run_workers(model, ctl, spec_yaml, cfg, workers: int, tmp: Path) -> float:  # type: ignore[no-untyped-def]
    out = tmp / f"w{workers}.h5"
    prov = Provenance(kind=VIABILITY_KIND, config_yaml=dump_yaml(cfg))
    ex = SerialExecutor() if workers == 1 else LocalExecutor(workers)
    t0 = time.perf_counter()
    with ex:
        vs.run(model, ctl, cfg, out, prov, controller_yaml=spec_yaml, executor=ex, overwrite=True)
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="skip the 21x21 DOP853 identity check (about 5 min)")
    ap.add_argument("--baseline-cells", type=int, default=24)
    args = ap.parse_args()

    model = load_model(PAPER / "model.yaml")
    base_cfg = vb.ViabilityConfig()
    ctls = {n: load_controller(PAPER / f"{n}.yaml", model) for n in ("mbc", "lqr")}
    mbc = ctls["mbc"]
    cfg21, K21, H21 = grid(base_cfg, 21)
    print(f"load average at start: {os.getloadavg()[0]:.1f}")
    print(
        f"machine: {os.cpu_count()} cores; default region knee {base_cfg.grid.knee_deg} deg, "
        f"hip {base_cfg.grid.hip_deg} deg"
    )
    vb.compute_cells(model, mbc, cfg21, K21[:2], H21[:2])  # compile / load the cache

    # 1. cost per cell, same initial conditions both ways
    rng = np.random.default_rng(0)
    sub = np.sort(rng.choice(K21.size, size=args.baseline_cells, replace=False))
    b_cost, b_integ, b_cpu, b_out = baseline(model, mbc, cfg21, K21[sub], H21[sub])
    e_cost, e_cpu, _ = engine_cost(model, mbc, cfg21, K21, H21)
    e_sub_cost, _, e_sub = engine_cost(model, mbc, cfg21, K21[sub], H21[sub])
    b_med = float(np.median(b_cost))
    print("\n== cost per cell (MBC, 5 s, full friction) ==")
    print(
        f"solve_ivp RK45 1e-6/1e-8, numpy RHS, {sub.size} cells: median {b_med * 1e3:.1f} ms "
        f"(integration alone {np.median(b_integ) * 1e3:.1f} ms)"
    )
    print(
        f"engine, 1 process, 21x21 = {K21.size} cells: {e_cost * 1e3:.3f} ms/cell "
        f"(same {sub.size} cells alone: {e_sub_cost * 1e3:.3f} ms/cell)"
    )
    print(
        f"ratio (baseline / engine, 1 process): {b_med / e_cost:.0f}x wall-clock; "
        f"{np.median(b_cpu) / e_cpu:.0f}x in CPU time ({np.median(b_cpu) * 1e3:.1f} vs {e_cpu * 1e3:.3f} ms)"
    )
    agree = np.array_equal(b_out, e_sub["outcome"])
    print(
        f"classifications of the {sub.size} cells: engine == solve_ivp RK45: {agree} "
        f"({int(np.sum(b_out == e_sub['outcome']))}/{sub.size})"
    )

    # 2. identity on 21x21 against tight-tolerance adaptive integration
    if not args.quick:
        print("\n== 21x21 identity vs per-cell DOP853 rtol=atol=1e-10 (no early stop, full 5 s) ==")
        for name, ctl in ctls.items():
            t0 = time.perf_counter()
            ref = vb.reference_cells(model, ctl, cfg21, K21, H21, method="DOP853", rtol=1e-10, atol=1e-10)
            dt_ref = time.perf_counter() - t0
            fast = vb.compute_cells(model, ctl, cfg21, K21, H21)
            same = int(np.sum(ref["outcome"] == fast["outcome"]))
            pk = np.nanmax(np.abs(ref["peak_torque_nm"] - fast["peak_torque_nm"]) / ref["peak_torque_nm"])
            counts = {n: int(np.sum(fast["outcome"] == i)) for i, n in enumerate(vb.OUTCOME_NAMES)}
            print(
                f"{name}: identical classifications {same}/{K21.size}; max rel. peak-torque diff {pk:.1e}; "
                f"outcomes {counts}; reference took {dt_ref:.0f} s"
            )

    # 3. scaling with grid size
    cfg81, K81, H81 = grid(base_cfg, 81)
    c81, _, _ = engine_cost(model, mbc, cfg81, K81, H81, repeats=1)
    print("\n== scaling (engine, 1 process) ==")
    print(f"21x21: {e_cost * 1e3:.3f} ms/cell, {e_cost * K21.size:.2f} s total")
    print(
        f"81x81: {c81 * 1e3:.3f} ms/cell, {c81 * K81.size:.2f} s total ({K81.size / K21.size:.1f}x cells, "
        f"{c81 * K81.size / (e_cost * K21.size):.1f}x time)"
    )

    # 4. 1 -> 2 worker processes, through the full run (chunks, HDF5 streaming)
    spec_yaml = dump_yaml(spec_to_mapping(read_spec(PAPER / "mbc.yaml")))
    with tempfile.TemporaryDirectory() as d:
        w1 = run_workers(model, mbc, spec_yaml, cfg81, 1, Path(d))
        w2 = run_workers(model, mbc, spec_yaml, cfg81, 2, Path(d))
    print(f"\nload average now: {os.getloadavg()[0]:.1f}")
    print("== workers (orthosis viability run, 81x81, chunks of 64, incl. process start-up) ==")
    print(
        f"1 worker: {w1:.2f} s ({w1 / K81.size * 1e3:.3f} ms/cell); 2 workers: {w2:.2f} s "
        f"({w2 / K81.size * 1e3:.3f} ms/cell); speed-up {w1 / w2:.2f}x"
    )
    print(f"ratio vs baseline with 2 workers: {b_med / (w2 / K81.size):.0f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
