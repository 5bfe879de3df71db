"""Viability engine vs per-cell ``solve_ivp``: cost per cell, start-up, scaling, memory, agreement.

Run: ``.venv/bin/python benchmarks/bench_viability.py [--quick]``

Baselines, both ``scipy.integrate.solve_ivp`` RK45 at rtol 1e-6, atol 1e-8, cell by cell, from the
same balanced initial conditions (configs/paper, MBC of Eq. 22, full friction, 5 s), on a subset of
cells (``--baseline-cells``):

* ``independent``: a scalar right-hand side written here from the paper's equations with ``math``,
  sharing no code with the package (the issue's reference: about 0.7 s a cell);
* ``own``: the package's numpy reference path, ``Plant.accel`` + ``controller.torques`` (slower per
  call, so it flatters the ratio).

The engine is measured three ways: marginal in-process cost per cell (one thread; one lane and the
CPU's widest), and whole ``orthosis viability`` processes (start-up, HDF5 and threads included) for
1, 21x21, 81x81 and 201x201 cells with 1 and 2 workers, with their peak resident memory.  Without
``--quick`` it also checks the engine's classifications on the 21x21 grid against per-cell DOP853 at
rtol 1e-10, for both controllers.  The machine is shared: timings are medians, quoted with the load.
"""

from __future__ import annotations

from orthosis_cli.parallel import single_threaded_blas

single_threaded_blas()  # as the CLI does, before numpy loads

import argparse
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from orthosis_cli.control.controllers import load_controller
from orthosis_cli.model.io import load_model
from orthosis_cli.model.plant import Plant
from orthosis_cli.sim import integrate, kernel
from orthosis_cli.sim import viability as vb
from orthosis_cli.sim.metrics import compute

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"


def grid(cfg: vb.ViabilityConfig, n: int) -> tuple[vb.ViabilityConfig, np.ndarray, np.ndarray]:
    c = replace(cfg, grid=replace(cfg.grid, knee_points=n, hip_points=n))
    k, h = c.grid.axes()
    K, H = np.meshgrid(k, h)
    return c, K.ravel(), H.ravel()


def independent_rhs(model, gains):  # type: ignore[no-untyped-def]
    """f(t, x) of the closed loop (full plant, Eq. 15 MBC) from the paper's equations, scalar floats only."""
    prm = model.params
    p1, p2, p3, p4, p5, p6 = (float(v) for v in model.geometry.phi)
    l1, l2, g = model.geometry.l1, model.geometry.l2, model.g
    kp, kd, thp, thd, th0, beta = prm.ankle_stiffness.as_tuple()
    thstar = model.ankle.theta_star
    d_ap, d_ad, d_k, d_h, c_k, c_h, b_k, b_h = prm.friction.as_tuple()
    a = prm.assumptions
    qr, qw, sw = a.ankle_damping_threshold_rad, a.ankle_damping_switch_width_rad, a.sign_smoothing_rad_per_s
    kh0, kh1, kh2, kk0, kk1, kk2, kh, kk = (float(v) for v in gains)

    def sig(v: float, w: float) -> float:
        return 1.0 / (1.0 + math.exp(-v / w))

    def f(_t: float, x: np.ndarray) -> list[float]:
        q1, q2, q3, d1, d2, d3 = (float(v) for v in x)
        w1, w2, w3 = d1, d1 + d2, d1 + d2 + d3
        c1, s1 = math.cos(q1), math.sin(q1)
        c2, s2, c3, s3 = math.cos(q2), math.sin(q2), math.cos(q3), math.sin(q3)
        c12, s12 = math.cos(q1 + q2), math.sin(q1 + q2)
        c123, s123 = math.cos(q1 + q2 + q3), math.sin(q1 + q2 + q3)
        c23, s23 = math.cos(q2 + q3), math.sin(q2 + q3)
        # controller (Eq. 13-15)
        L = (p2 + l1 * p3 * c2 + l1 * p5 * c23) * w1 + (p4 + l1 * p3 * c2 + l2 * p5 * c3) * w2
        L += (p6 + l1 * p5 * c23 + l2 * p5 * c3) * w3
        Lp = -g * (p1 * c1 + p3 * c12 + p5 * c123)
        Lpp = g * (w1 * s1 * p1 + w2 * s12 * p3 + w3 * s123 * p5)
        u2 = kh0 * L + kh1 * Lp + kh2 * Lpp + kh * (q1 - math.pi / 2) + g * (p3 * c12 + p5 * c123)
        u3 = kk0 * L + kk1 * Lp + kk2 * Lpp + kk * q2 + g * p5 * c123
        # foot (Eq. 8, theta_p in the plantarflexion term) and friction (Eq. 12, smoothed)
        th = q1 - math.pi / 2 + thstar
        S = sig(th - th0, beta)
        u1 = -((1 - S) * kp * (th - thp) + S * kd * (th - thd))
        sa = sig(q1 - math.pi / 2 - qr, qw)
        f1 = ((1 - sa) * d_ap + sa * d_ad) * d1
        f2 = d_k * d2 + c_k * (2 * sig(d2, sw) - 1) + b_k
        f3 = d_h * d3 + c_h * (2 * sig(d3, sw) - 1) + b_h
        # M(q) qdd + h + G = u - F, relative coordinates
        m12, m13, m23 = l1 * p3 * c2, l1 * p5 * c23, l2 * p5 * c3
        M = np.array(
            [
                [p2 + p4 + p6 + 2 * (m12 + m13 + m23), m12 + m13 + p4 + 2 * m23 + p6, m13 + m23 + p6],
                [m12 + m13 + p4 + 2 * m23 + p6, p4 + 2 * m23 + p6, m23 + p6],
                [m13 + m23 + p6, m23 + p6, p6],
            ]
        )
        hh1 = -l1 * p3 * s2 * w2**2 - l1 * p5 * s23 * w3**2
        hh2 = l1 * p3 * s2 * w1**2 - l2 * p5 * s3 * w3**2
        hh3 = l1 * p5 * s23 * w1**2 + l2 * p5 * s3 * w2**2
        G3 = g * p5 * c123
        G2 = g * p3 * c12 + G3
        G1 = g * p1 * c1 + G2
        b = [u1 - f1 - (hh1 + hh2 + hh3) - G1, u2 - f2 - (hh2 + hh3) - G2, u3 - f3 - hh3 - G3]
        qdd = np.linalg.solve(M, b)
        return [d1, d2, d3, float(qdd[0]), float(qdd[1]), float(qdd[2])]

    return f


def baseline(model, ctl, cfg, knee, hip, independent: bool):  # type: ignore[no-untyped-def]
    """solve_ivp RK45 (1e-6, 1e-8) one cell at a time; metrics on the package's outputs."""
    from scipy.integrate import solve_ivp

    loop = integrate.ClosedLoop(Plant(model, cfg.plant), ctl)
    f = independent_rhs(model, ctl.gains.as_array()) if independent else loop.rhs
    X0 = vb.initial_states(model, knee, hip)
    t = np.arange(cfg.n_steps + 1) * cfg.engine.dt_s
    a = model.params.assumptions
    costs, outcomes = [], []
    for x0 in X0:
        t0 = time.perf_counter()
        sol = solve_ivp(f, (0.0, t[-1]), x0, method="RK45", t_eval=t, rtol=1e-6, atol=1e-8)
        X = sol.y.T
        out = loop.outputs(X)
        m = compute(t, X[:, :3], out["u"][:, 1:], out["zmp"], (a.support_heel_m, a.support_toe_m), cfg.thresholds)
        costs.append(time.perf_counter() - t0)
        h, z, d = bool(m["hyperextended"]), bool(m["zmp_exit"]), bool(m["destabilised"])
        outcomes.append(vb.DESTABILISED if d else vb.BOTH if h and z else vb.HYPER if h else vb.ZMP_EXIT if z else 0)
    return float(np.median(costs)), np.array(outcomes, dtype=np.int8)


def marginal(model, ctl, cfg, knee, hip, lanes: int, repeats: int = 3) -> float:  # type: ignore[no-untyped-def]
    """In-process seconds per cell of kernel.run_cells alone, one thread."""
    X0 = vb.initial_states(model, knee, hip)
    X0 = np.ascontiguousarray(X0[~np.isnan(X0[:, 0])])
    p, c = kernel.pack(Plant(model, cfg.plant), ctl)
    z = np.zeros(len(X0), dtype=np.int64)
    s = vb.engine_settings(cfg)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        kernel.run_cells(X0, p[None], c[None], z, z, s, lanes=lanes)
        times.append((time.perf_counter() - t0) / len(X0))
    return statistics.median(times)


def whole_process(n: int, workers: int, tmp: Path, repeats: int = 3) -> tuple[float, float]:
    """Median wall time and peak RSS (MB) of `orthosis viability` on an n x n default-region grid."""
    cfg = tmp / f"g{n}.yaml"
    if n == 1:
        cfg.write_text(
            "grid:\n  knee_deg: [-23.6, -23.6]\n  hip_deg: [54.0, 54.0]\n  knee_points: 1\n  hip_points: 1\n"
        )
    else:
        cfg.write_text(f"grid:\n  knee_points: {n}\n  hip_points: {n}\n")
    cmd = [str(Path(sys.executable).parent / "orthosis"), "viability", "--model", str(PAPER / "model.yaml")]
    cmd += ["--controller", str(PAPER / "mbc.yaml"), "--config", str(cfg), "--out", str(tmp / f"m{n}.h5")]
    cmd += ["--overwrite", "--workers", str(workers)]
    walls, rss = [], []
    for _ in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        walls.append(time.perf_counter() - t0)
        rss.append(max(before, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss) / 1024)
    return statistics.median(walls), max(rss)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="skip the 21x21 DOP853 identity check and 201x201")
    ap.add_argument("--baseline-cells", type=int, default=12)
    args = ap.parse_args()

    model = load_model(PAPER / "model.yaml")
    base = vb.ViabilityConfig()
    ctls = {n: load_controller(PAPER / f"{n}.yaml", model) for n in ("mbc", "lqr")}
    mbc = ctls["mbc"]
    cfg21, K21, H21 = grid(base, 21)
    print(f"load average at start: {os.getloadavg()[0]:.2f}; {os.cpu_count()} cores; kernel lanes {kernel.LANES}")

    rng = np.random.default_rng(0)
    sub = np.sort(rng.choice(K21.size, size=args.baseline_cells, replace=False))
    b_ind, out_ind = baseline(model, mbc, cfg21, K21[sub], H21[sub], independent=True)
    b_own, out_own = baseline(model, mbc, cfg21, K21[sub], H21[sub], independent=False)
    eng = vb.compute_cells(model, mbc, cfg21, K21[sub], H21[sub])
    print("\n== baselines: solve_ivp RK45 rtol 1e-6 atol 1e-8, one cell at a time (MBC, 5 s, full friction) ==")
    print(f"independent scalar RHS: {b_ind * 1e3:.0f} ms/cell; the package's numpy RHS: {b_own * 1e3:.0f} ms/cell")
    print(
        f"classifications of the {sub.size} cells, engine == independent: {np.array_equal(out_ind, eng['outcome'])}, "
        f"engine == numpy RHS: {np.array_equal(out_own, eng['outcome'])}"
    )

    print("\n== engine, marginal per cell, in-process, one thread (21x21) ==")
    for lanes in sorted({1, kernel.LANES}):
        m = marginal(model, mbc, cfg21, K21, H21, lanes)
        print(f"{lanes} lane(s): {m * 1e3:.3f} ms/cell; {b_ind / m:.0f}x independent, {b_own / m:.0f}x numpy RHS")

    print("\n== whole process: orthosis viability (start-up, threads, HDF5 included) ==")
    sizes = (1, 21, 81) if args.quick else (1, 21, 81, 201)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for n in sizes:
            row = []
            walls = {}
            for w in (1, 2):
                wall, rss = whole_process(n, w, tmp, repeats=3 if n <= 81 else 1)
                walls[w] = wall
                per = wall / (n * n)
                row.append(
                    f"{w} worker(s) {wall:.2f} s ({per * 1e3:.3f} ms/cell, {b_ind / per:.0f}x ind.), {rss:.0f} MB"
                )
            print(f"{n}x{n}: " + "; ".join(row) + f"; 1 -> 2 workers {walls[1] / walls[2]:.2f}x")

    if not args.quick:
        print("\n== 21x21 identity vs per-cell DOP853 rtol=atol=1e-10 (no early stop, full 5 s) ==")
        for name, ctl in ctls.items():
            ref = vb.reference_cells(model, ctl, cfg21, K21, H21, method="DOP853", rtol=1e-10, atol=1e-10)
            fast = vb.compute_cells(model, ctl, cfg21, K21, H21)
            same = int(np.sum(ref["outcome"] == fast["outcome"]))
            pk = np.nanmax(np.abs(ref["peak_torque_nm"] - fast["peak_torque_nm"]) / ref["peak_torque_nm"])
            print(f"{name}: identical classifications {same}/{K21.size}; max rel. peak-torque difference {pk:.1e}")
    print(f"\nload average at the end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
