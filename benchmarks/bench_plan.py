"""Plan: the Riccati sweep's method and tolerance against a tight reference, and the law's cost per call.

Run: ``.venv/bin/python benchmarks/bench_plan.py [PLAN.h5]`` (a plan ``orthosis plan`` wrote with
``configs/paper/plan.yaml``; without one, the Sect. 4.1 crouch is planned first).

Also: the equilibrium the upright LQR after the plan holds on the nominal plant (where every tracked run
ends up), solved with ``fsolve`` on ``Plant.accel`` under that law.

The plan's reference is re-linearised at its knots (:func:`orthosis_cli.plan.tvlqr.linearise`) and the
sweep run with each method; its gains are compared with those of ``DOP853`` at ``rtol = atol = 1e-12``
(the baseline of the same run), as the largest gain error over the largest gain.  Then the numpy
tracking law's time per call (one state) and per batch of 1000, the figure a compiled copy replaces.
"""

from __future__ import annotations

from orthosis_cli.parallel import single_threaded_blas

single_threaded_blas()

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from orthosis_cli.config import load
from orthosis_cli.control.tracking import X_UPRIGHT
from orthosis_cli.model.io import load_model
from orthosis_cli.model.plant import Plant
from orthosis_cli.plan.artefact import read_plan
from orthosis_cli.plan.config import PlanConfig
from orthosis_cli.plan.tvlqr import gains, linearisation, linearise, riccati_sweep

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"
METHODS = [("LSODA", 1e-8), ("LSODA", 1e-10), ("DOP853", 1e-8), ("DOP853", 1e-10), ("RK45", 1e-8), ("Radau", 1e-8)]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("plan", type=Path, nargs="?", help="a plan.h5 of configs/paper/plan.yaml (default: the crouch's)")
    args = ap.parse_args()
    model = load_model(PAPER / "model.yaml")
    cfg = load(PlanConfig, PAPER / "plan.yaml")
    if args.plan is None:
        # make bench runs every benchmark without arguments: plan Sect. 4.1's crouch first (about 10 s)
        tmp = tempfile.TemporaryDirectory()  # removed when main returns
        args.plan = Path(tmp.name) / "crouch.h5"
        cmd = [sys.executable, "-m", "orthosis_cli", "plan", "--model", str(PAPER / "model.yaml"), "-q"]
        cmd += ["--knee-deg", "-23.6", "--hip-deg", "54", "--config", str(PAPER / "plan.yaml"), "--out", str(args.plan)]
        subprocess.run(cmd, check=True)
    p = read_plan(args.plan)
    p.require_model(model, args.plan)
    Q, R = p.weights["Q"], p.weights["R"]
    t0 = time.perf_counter()
    A, B = linearise(linearisation(model, cfg.plant), p.x_ref, p.u_ref)
    print(f"linearisation at {p.t.size} knots: {time.perf_counter() - t0:.2f} s (with building the function)")
    t0 = time.perf_counter()
    K_ref = gains(B, riccati_sweep(p.t, A, B, Q, R, p.P_upright, "DOP853", 1e-12, 1e-12), R)
    print(f"baseline DOP853 at 1e-12: {time.perf_counter() - t0:.2f} s")
    scale = float(np.abs(K_ref).max())
    for method, tol in METHODS:
        t0 = time.perf_counter()
        K = gains(B, riccati_sweep(p.t, A, B, Q, R, p.P_upright, method, tol, tol), R)
        sec = time.perf_counter() - t0
        err = float(np.abs(K - K_ref).max()) / scale
        print(f"{method:>7} at {tol:.0e}: {sec:6.2f} s, largest gain error {err:.2e} of the largest gain")
    print(f"the stored table against the baseline: {float(np.abs(p.K - K_ref).max()) / scale:.2e}")
    law = p.law()
    rng = np.random.default_rng(0)
    x = p.x_ref[len(p.t) // 3] + rng.normal(0, 0.01, 6)
    n = 2000
    t0 = time.perf_counter()
    for k in range(n):
        law.at(k * p.horizon_s / n, x)
    print(f"tracking law, one state: {(time.perf_counter() - t0) / n * 1e6:.1f} us a call")
    xs = p.x_ref[rng.integers(0, p.t.size, 1000)] + rng.normal(0, 0.01, (1000, 6))
    ts = rng.uniform(0, p.horizon_s + 1.0, 1000)
    t0 = time.perf_counter()
    for _ in range(20):
        law.at(ts, xs)
    print(f"tracking law, 1000 states: {(time.perf_counter() - t0) / 20 * 1e3:.2f} ms a call")
    from scipy.optimize import fsolve

    plant = Plant(model, cfg.plant)

    def rest(q: np.ndarray) -> np.ndarray:
        x = np.concatenate([q, np.zeros(3)])
        return plant.accel(q, np.zeros(3), law.at(p.horizon_s + 1.0, x))

    q = fsolve(rest, X_UPRIGHT[:3], xtol=1e-12)
    eq = ", ".join(f"{v:.3f}" for v in np.degrees(q - X_UPRIGHT[:3]))
    print(f"the upright LQR's equilibrium on the nominal plant: ankle, knee, hip {eq} deg from upright")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
