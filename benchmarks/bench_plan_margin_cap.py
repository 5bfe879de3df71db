"""A plan's margin levels with and without ``solver.margin_max_iter``: the time of the levels that fail.

Run: ``.venv/bin/python benchmarks/bench_plan_margin_cap.py [--knee-deg K --hip-deg H]`` (about 5 minutes).

A plan tries its margin levels tight first (:func:`orthosis_cli.plan.trajectory.plan`). A level with an
optimum converges in tens to hundreds of IPOPT iterations; one with none runs to ``max_iter`` (3000) or
to IPOPT's infeasibility verdict, and on the coarse map's library those failed levels were most of its
time.  The baseline, measured in the same run, is the same plan with ``margin_max_iter: null`` (every
level to ``max_iter``); the start is the coarse map's slowest (knee -7.5, hip 0 deg: level 1 ran to
3000 iterations).  The two plans must be the same bit for bit.

Measured 2026-12-24 on this 2-core machine with nothing else running: 45.8 s against the baseline's
201.9 s (4.41x faster; level 1 cut at 1000 iterations after 39.5 s, where its 3000 took 197.9 s), the
same plan bit for bit (level 2).  On the coarse map's whole library: docs/plan.md.
"""

from __future__ import annotations

from orthosis_cli.parallel import single_threaded_blas

single_threaded_blas()

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from orthosis_cli.config import load
from orthosis_cli.model.io import load_model
from orthosis_cli.plan import trajectory
from orthosis_cli.plan.config import PlanConfig
from orthosis_cli.sim.viability import initial_states

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--knee-deg", type=float, default=-7.5)
    ap.add_argument("--hip-deg", type=float, default=0.0)
    args = ap.parse_args()
    model = load_model(PAPER / "model.yaml")
    shipped = load(PlanConfig, PAPER / "plan.yaml")
    x0 = initial_states(model, np.array([args.knee_deg]), np.array([args.hip_deg]))[0]
    runs = {}
    for name, cap in (("baseline (margin_max_iter: null)", None), ("shipped", shipped.solver.margin_max_iter)):
        cfg = dataclasses.replace(shipped, solver=dataclasses.replace(shipped.solver, margin_max_iter=cap))
        t0 = time.perf_counter()
        p, _ = trajectory.plan(model, cfg, x0, notify=lambda line: print("  " + line, flush=True))
        runs[name] = (time.perf_counter() - t0, p)
        its = ", ".join(f"level {a.level + 1}: {a.iterations}" for a in p.attempts)
        print(f"{name}: margin_max_iter {cap}, {runs[name][0]:.1f} s wall, level {p.level + 1}; iterations {its}")
    (tb, pb), (ts, ps) = runs.values()
    same = pb.level == ps.level and np.array_equal(pb.solution.w, ps.solution.w)
    print(f"start knee {args.knee_deg:g}, hip {args.hip_deg:g} deg: shipped / baseline wall {ts / tb:.2f} "
          f"({tb / ts:.2f}x faster); the same plan bit for bit: {same}")  # fmt: skip
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
