"""Groundwork for issue 25 (MPC): one real-time iteration per control period, and what its QP costs.

Run: ``.venv/bin/python benchmarks/bench_mpc_rti.py [--qp qrqp daqp] [--intervals 25]`` (about a minute each).

Not a shipped controller yet: this measures whether a Gauss-Newton real-time iteration (one SQP step
per period, warm from the previous solution shifted by one interval) on the savable transcription's
dynamics can stand the orthosis up from the Sect. 4.1 crouch within 17.2 Nm, and what one step costs
with the QP solvers CasADi's wheel ships.  The prediction model is savable's
(:func:`orthosis_cli.savable.transcription.dynamics_function`, so ``Plant.accel`` of the plan config's
plant), RK4 with two substeps per 20 ms interval, 25 intervals (0.5 s); the knee, ZMP and torque limits
are savable's path constraints at every node; the cost is the plan config's Q and R along the horizon
and the upright LQR's cost-to-go at its end.  The plant is the same model, RK4 at 1 ms, the torque held
over each 10 ms period.  A QP that fails falls back to the upright LQR for that period (counted).

Each solver's step time is its own: the linearisation (one CasADi call: the constraints, their
Jacobian and the cost's gradient) and the QP.  The baseline, in the same run, is the first solver given.

Measured 2026-12-24 on this 2-core machine beside a ``.ci/run`` (load about 3), the defaults: both
solvers stood the orthosis up from the crouch with no failed QP (after 3 s 0.17 and 0.15 deg from
upright, peak 17.2 Nm, the knee at most 0.62 and 1.13 deg against the 2 deg threshold); a step took a
median of 127.7 ms with qrqp (99th percentile 392 ms) and 10.7 ms with daqp (29.2 ms), 0.08 of qrqp's,
the linearisation 2.5 ms of it.  In an earlier shape (20 intervals of 25 ms) osqp failed 229 of 300 QPs
and a cold proxqp QP took 39 ms.  None meets the issue's 2 ms median or a 10 ms period's 99th percentile;
the next levers are a structure-exploiting QP (hpipm with the stage structure, or condensing to the
torques) and a compiled linearisation.  A first try of condensing (the states eliminated through the
linearised dynamics, a dense QP in the 50 torques, daqp; not in this script) solved the first QP in
0.42 ms, but from 0.43 s of the crouch on daqp returned no solution at most periods (the upright LQR
took over and the run did not stand up): unresolved, possibly the condensed Hessian's conditioning.
"""

from __future__ import annotations

from orthosis_cli.parallel import single_threaded_blas

single_threaded_blas()

import argparse
import math
import time
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from orthosis_cli.config import load
from orthosis_cli.model.io import load_model
from orthosis_cli.model.plant import Plant
from orthosis_cli.plan.config import PlanConfig
from orthosis_cli.plan.tvlqr import upright_lqr
from orthosis_cli.savable.transcription import dynamics_function
from orthosis_cli.sim.viability import initial_states

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"
X_UP = np.array([math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
PERIOD, DT, SUB = 0.01, 0.02, 2  # control period, interval, RK4 substeps per interval


class RTI:
    """The multiple-shooting problem, its linearisation and one QP solver (Gauss-Newton Hessian)."""

    def __init__(self, n: int, qpsol: str) -> None:
        model = load_model(PAPER / "model.yaml")
        cfg = load(PlanConfig, PAPER / "plan.yaml")
        self.model, self.n, self.lim = model, n, cfg.torque_limit_nm
        F = dynamics_function(model, Plant(model, cfg.plant))
        x, u = ca.SX.sym("x", 6), ca.SX.sym("u", 2)
        h, xn = DT / SUB, x
        for _ in range(SUB):
            k1 = F(xn, u, 0, 0)[0]
            k2 = F(xn + h / 2 * k1, u, 0, 0)[0]
            k3 = F(xn + h / 2 * k2, u, 0, 0)[0]
            k4 = F(xn + h * k3, u, 0, 0)[0]
            xn = xn + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        step = ca.Function("step", [x, u], [xn])
        self.xdot = ca.Function("xdot", [x, u], [F(x, u, 0, 0)[0]]).expand()
        Q, R, _, _ = cfg.tvlqr.weights()
        self.K_inf, P_inf = upright_lqr(model, cfg.tvlqr, cfg.plant)
        nz = 6 * (n + 1) + 2 * n
        z, x0 = ca.SX.sym("z", nz), ca.SX.sym("x0", 6)
        X, U = ca.reshape(z[: 6 * (n + 1)], 6, n + 1), ca.reshape(z[6 * (n + 1) :], 2, n)
        g = [X[:, 0] - x0] + [step(X[:, k], U[:, k]) - X[:, k + 1] for k in range(n)]
        path = [F(X[:, k], U[:, min(k, n - 1)], 0, 0)[1] for k in range(n + 1)]
        G = ca.vertcat(*g, *path)
        th = cfg.thresholds
        lo, hi = (
            np.array([-np.inf, 0.0, -np.inf, 0.0]),
            np.array([math.radians(th.hyperextension_deg), np.inf, 0.0, np.inf]),
        )
        self.lbg = np.concatenate([np.zeros(6 * (n + 1)), np.tile(lo, n + 1)])
        self.ubg = np.concatenate([np.zeros(6 * (n + 1)), np.tile(hi, n + 1)])
        H = np.zeros((nz, nz))
        for k in range(n):
            H[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = Q * DT
            i = 6 * (n + 1) + 2 * k
            H[i : i + 2, i : i + 2] = R * DT
        H[6 * n : 6 * n + 6, 6 * n : 6 * n + 6] = P_inf
        self.H = ca.DM(H)
        ref = np.concatenate([np.tile(X_UP, n + 1), np.zeros(2 * n)])
        self.lin = ca.Function("lin", [z, x0], [G, ca.jacobian(G, z), self.H @ (z - ref)]).expand()
        opts: dict[str, Any] = {"error_on_fail": False}
        if qpsol == "qrqp":
            opts.update({"print_iter": False, "print_header": False, "print_info": False})
        self.qp = ca.conic("qp", qpsol, {"h": self.H.sparsity(), "a": ca.jacobian(G, z).sparsity()}, opts)
        self.lbz = np.concatenate([np.full(6 * (n + 1), -np.inf), np.full(2 * n, -self.lim)])

    def shifted(self, z: np.ndarray) -> np.ndarray:
        n = self.n
        X, U = z[: 6 * (n + 1)].reshape(n + 1, 6), z[6 * (n + 1) :].reshape(n, 2)
        return np.concatenate([np.vstack([X[1:], X[-1:]]).ravel(), np.vstack([U[1:], U[-1:]]).ravel()])

    def run(self, duration: float = 3.0) -> dict[str, float]:
        n = self.n
        xc = initial_states(self.model, np.array([-23.6]), np.array([54.0]))[0]
        z = np.concatenate([np.tile(xc, n + 1), np.zeros(2 * n)])
        lin_s, step_s, fails, peak, knee = [], [], 0, 0.0, -np.inf
        per_interval = round(DT / PERIOD)
        for i in range(round(duration / PERIOD)):
            t0 = time.perf_counter()
            G, A, g = self.lin(z, xc)
            t1 = time.perf_counter()
            G = np.asarray(G).ravel()
            r = self.qp(h=self.H, g=g, a=A, lba=self.lbg - G, uba=self.ubg - G, lbx=self.lbz - z, ubx=-self.lbz - z)
            dz = np.asarray(r["x"]).ravel()
            ok = bool(self.qp.stats().get("success", False)) and bool(np.all(np.isfinite(dz)))
            lin_s.append(t1 - t0)
            step_s.append(time.perf_counter() - t0)
            if ok:
                z = z + dz
                uc = z[6 * (n + 1) : 6 * (n + 1) + 2].copy()
            else:
                fails += 1
                uc = np.clip(-self.K_inf @ (xc - X_UP), -self.lim, self.lim)
            peak, knee = max(peak, float(np.abs(uc).max())), max(knee, float(xc[1]))
            for _ in range(10):  # the plant, RK4 at 1 ms, the torque held
                k1 = np.asarray(self.xdot(xc, uc)).ravel()
                k2 = np.asarray(self.xdot(xc + 5e-4 * k1, uc)).ravel()
                k3 = np.asarray(self.xdot(xc + 5e-4 * k2, uc)).ravel()
                k4 = np.asarray(self.xdot(xc + 1e-3 * k3, uc)).ravel()
                xc = xc + 1e-3 / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            if i % per_interval == per_interval - 1:
                z = self.shifted(z)
        ms = np.array(step_s) * 1e3
        return {
            "median_ms": float(np.median(ms)),
            "p99_ms": float(np.percentile(ms, 99)),
            "worst_ms": float(ms.max()),
            "lin_median_ms": float(np.median(lin_s) * 1e3),
            "fails": fails,
            "steps": len(ms),
            "final_dev_deg": float(np.degrees(np.abs(xc[:3] - X_UP[:3])).max()),
            "peak_torque_nm": peak,
            "max_knee_deg": math.degrees(knee),
        }


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--qp", nargs="+", default=["qrqp", "daqp"])
    ap.add_argument("--intervals", type=int, default=25)
    args = ap.parse_args()
    base = None
    for name in args.qp:
        r = RTI(args.intervals, name).run()
        base = base or r["median_ms"]
        print(f"{name}: step median {r['median_ms']:.2f} ms (linearisation {r['lin_median_ms']:.2f}), 99th "
              f"percentile {r['p99_ms']:.2f}, worst {r['worst_ms']:.2f} ms; {r['fails']} of {r['steps']} QPs "
              f"failed; after 3 s {r['final_dev_deg']:.2f} deg from upright, peak {r['peak_torque_nm']:.2f} Nm, "
              f"knee at most {r['max_knee_deg']:.2f} deg; median / baseline {r['median_ms'] / base:.2f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
