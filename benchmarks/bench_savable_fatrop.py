"""A lever for savable measured and rejected: fatrop (CasADi's structure-exploiting interior point) on the same NLP.

Run: ``.venv/bin/python benchmarks/bench_savable_fatrop.py``

fatrop solves an optimal-control problem by a Riccati recursion over its stages, but it needs the
problem written stage by stage: each stage's variables together, the gap-closing constraints
``x_{k+1} = ...`` first, and no constraint reaching into the next stage.  The savable transcription
(:mod:`orthosis_cli.savable.transcription`) has torques linear in each interval, so interval k reads
the torque of mesh point k + 1; here that torque is carried as part of the state (state ``[x_k, u_k]``,
control ``[u_{k+1}, collocation states]``), which is the same NLP in fatrop's order: the same Radau
points, the same ``Plant.accel`` through :func:`~orthosis_cli.savable.transcription.dynamics_function`,
the same bounds, back-offs and effort.  The baseline, measured in the same run, is the shipped
IPOPT transcription from the same cold guess.

Measured 2026-12-24 on this 2-core machine beside a make fuzz run (load about 3), the six starts
below: fatrop converged on 2 of 6, IPOPT on 6 of 6.  Where fatrop converged it took 0.86x IPOPT's
time (1.16x and 1.17x faster: 17 and 13 ms an iteration against IPOPT's 30 and 21 ms, but 112 and 78
iterations against 76 and 56); where it failed it stopped after 50-90 iterations and 39-45 s, about
ten times IPOPT's whole solve (median over the six: 0.15x).  Rejected: at best a sixth faster on the
starts it can solve, and an IPOPT fallback would pay both solves on the others.
"""

from __future__ import annotations

from orthosis_cli.parallel import single_threaded_blas

single_threaded_blas()

import math
import statistics
import time
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from orthosis_cli.config import load
from orthosis_cli.model.io import load_model
from orthosis_cli.model.model import Model
from orthosis_cli.model.plant import Plant
from orthosis_cli.savable import transcription as tr
from orthosis_cli.savable.config import SavableConfig
from orthosis_cli.sim.viability import initial_states

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"
SAMPLE = [(-20.0, 40.0), (-10.0, 20.0), (-25.0, 50.0), (-5.0, 0.0), (-30.0, 60.0), (-15.0, 10.0)]


class StageWise:
    """The savable NLP in fatrop's stage order (see the module's docstring)."""

    def __init__(self, model: Model, cfg: SavableConfig) -> None:
        col = cfg.collocation
        t = cfg.mesh
        n, d = t.size - 1, col.degree
        self.n, self.d = n, d
        h = np.diff(t)
        C, D, tau = tr._collocation_matrices(d, col.scheme)
        F = tr.dynamics_function(model, Plant(model, cfg.plant))
        x0, margin = ca.MX.sym("x0", 6), ca.MX.sym("margin", 3)
        th = cfg.thresholds
        lo = np.array([-np.inf, 0.0, -np.inf, 0.0])
        hi = np.array([math.radians(th.hyperextension_deg), np.inf, 0.0, np.inf])
        X = [ca.MX.sym(f"X{k}", 6) for k in range(n + 1)]
        Up = [ca.MX.sym(f"U{k}", 2) for k in range(n + 1)]
        Un = [ca.MX.sym(f"Un{k}", 2) for k in range(n)]
        Xc = [ca.MX.sym(f"Xc{k}", 6, d) for k in range(n)]
        g: list[Any] = []
        lbg: list[Any] = []
        ubg: list[Any] = []
        eq: list[bool] = []

        def add(expr: Any, lower: Any, upper: Any, equality: bool) -> None:
            g.append(expr)
            lbg.append(np.broadcast_to(lower, (expr.shape[0],)))
            ubg.append(np.broadcast_to(upper, (expr.shape[0],)))
            eq.extend([equality] * expr.shape[0])

        w: list[Any] = []
        for k in range(n + 1):
            w += [X[k], Up[k]] + ([Un[k], ca.vec(Xc[k])] if k < n else [])
        effort: Any = 0
        for k in range(n):
            end = D[0] * X[k]
            for r in range(d):
                end = end + D[r + 1] * Xc[k][:, r]
            add(X[k + 1] - end, 0.0, 0.0, True)
            add(Up[k + 1] - Un[k], 0.0, 0.0, True)
            if k == 0:
                add(X[0] - x0, 0.0, 0.0, True)
            paths = []
            for j in range(1, d + 1):
                fc, pc = F(Xc[k][:, j - 1], (1 - tau[j]) * Up[k] + tau[j] * Un[k], margin[0], margin[1])
                slope = C[0, j] * X[k]
                for r in range(d):
                    slope = slope + C[r + 1, j] * Xc[k][:, r]
                add(h[k] * fc - slope, 0.0, 0.0, True)
                paths.append(pc)
            for pc in paths:
                add(pc, lo, hi, False)
            add(F(X[k], Up[k], margin[0], margin[1])[1], lo, hi, False)
            effort = effort + h[k] * ca.sum1(Up[k] * Up[k] + Up[k] * Un[k] + Un[k] * Un[k]) / 3.0
        add(F(X[n], Up[n], margin[0], margin[1])[1], lo, hi, False)
        band = math.radians(th.settle_band_deg)
        add(X[n][:3] - tr.Q0 + margin[2], -np.inf, band, False)
        add(X[n][:3] - tr.Q0 - margin[2], -band, np.inf, False)
        s = cfg.solver
        opts: dict[str, Any] = {
            "expand": True,
            "print_time": False,
            "structure_detection": "auto",
            "equality": eq,
            "fatrop": {"print_level": 0, "max_iter": s.max_iter, "tol": s.tol},
        }
        nlp = {"x": ca.vcat(w), "p": ca.vertcat(x0, margin), "f": effort, "g": ca.vcat(g)}
        self.solver = ca.nlpsol("savable_fatrop", "fatrop", nlp, opts)
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        lim = cfg.torque_limit_nm
        lbw: list[float] = []
        for k in range(n + 1):
            lbw += [-np.inf] * 6 + [-lim] * 2 + ([-lim] * 2 + [-np.inf] * 6 * d if k < n else [])
        self.lbw = np.array(lbw)
        self.ubw = -self.lbw

    def reorder(self, w: np.ndarray) -> np.ndarray:
        """A decision vector of the shipped transcription in this stage order."""
        n, d = self.n, self.d
        X = w[: 6 * (n + 1)].reshape(n + 1, 6)
        Xc = w[6 * (n + 1) : 6 * (n + 1) + 6 * n * d].reshape(n * d, 6).T
        U = w[6 * (n + 1) + 6 * n * d :].reshape(n + 1, 2)
        parts: list[np.ndarray] = []
        for k in range(n + 1):
            parts += [X[k], U[k]] + ([U[k + 1], Xc[:, k * d : (k + 1) * d].ravel(order="F")] if k < n else [])
        return np.concatenate(parts)


def main() -> int:
    model = load_model(PAPER / "model.yaml")
    cfg = load(SavableConfig, PAPER / "savable.yaml")
    base = tr.Transcription(model, cfg)
    stage = StageWise(model, cfg)
    b = cfg.solver
    margin = [math.radians(b.backoff_knee_deg), b.backoff_zmp_m, math.radians(b.backoff_band_deg)]
    ratios, ok = [], 0
    print(f"{'start':>14}  {'IPOPT':>28}  {'fatrop':>28}  ratio")
    for knee, hip in SAMPLE:
        x0 = initial_states(model, np.array([knee]), np.array([hip]))[0]
        if np.isnan(x0[0]):
            continue
        ref = base.solve(x0)
        t0 = time.perf_counter()
        res = stage.solver(
            x0=stage.reorder(base.guess(x0)),
            p=np.concatenate([x0, margin]),
            lbx=stage.lbw,
            ubx=stage.ubw,
            lbg=stage.lbg,
            ubg=stage.ubg,
        )
        sec = time.perf_counter() - t0
        st = stage.solver.stats()
        good = bool(st.get("success"))
        ok += good
        ratios.append(ref.seconds / sec)
        print(
            f"{knee:6g},{hip:6g} deg  {'ok' if ref.succeeded else 'no':>3} {ref.iterations:4d} it "
            f"{ref.seconds:6.2f} s J {ref.effort:7.3f}  {'ok' if good else 'no':>3} {st.get('iter_count', 0):4d} it "
            f"{sec:6.2f} s J {float(res['f']):7.3f}  {ref.seconds / sec:4.2f}x"
        )
    print(f"fatrop converged on {ok} of {len(ratios)}; median speed-up {statistics.median(ratios):.2f}x (IPOPT = 1)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
