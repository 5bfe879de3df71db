"""Synthesis speed: objective evaluations per second, affine form vs re-linearising, and a default MBC run.

Three ways to get J for one MBC gain vector, measured in the same run (medians of repeats):

* affine: the precomputed A(k) = A0 + sum k_i A_i (what ``synthesize`` uses);
* re-linearise (analytic): build the linear plant and the MBC Jacobians from the model, then A;
* re-linearise (numerical): complex-step Jacobian of the nonlinear closed loop (Plant + MBC).

Then the wall time of ``synthesize --type mbc`` with the shipped default config (100 starts) on
``--workers`` local processes; ``--starts N`` runs fewer and extrapolates linearly (said so in the output).

Run:  .venv/bin/python benchmarks/bench_synthesis.py [--starts 100] [--workers 2] [--skip-synthesis]
"""

from __future__ import annotations

from orthosis_cli.parallel import single_threaded_blas

single_threaded_blas()  # as the CLI does, before numpy loads

import argparse
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from orthosis_cli.api import load_model
from orthosis_cli.config import load
from orthosis_cli.control.analysis import AnalyzeConfig, analyze
from orthosis_cli.control.controllers import MBCGains, MomentumController
from orthosis_cli.control.linearize import linear_plant
from orthosis_cli.control.objective import ObjectiveConfig, objective, objective_terms
from orthosis_cli.control.problems import MBCProblem
from orthosis_cli.control.sampling import mbc_proposal
from orthosis_cli.design.synthesis import SynthesisConfig, synthesize
from orthosis_cli.model import Q0, Model
from orthosis_cli.model.plant import Plant, PlantOptions
from orthosis_cli.parallel import make_executor

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"
CFG = ObjectiveConfig()


def _pass_time(fn: Callable[[np.ndarray], float], gains: np.ndarray) -> float:
    t0 = time.perf_counter()
    for k in gains:
        fn(k)
    return (time.perf_counter() - t0) / len(gains)


def _interleaved(fns: dict[str, Callable[[np.ndarray], float]], gains: np.ndarray, repeats: int) -> dict[str, Any]:
    """Seconds per evaluation for each path, the paths timed in turn within every repeat.

    On a shared machine the load changes between repeats; timing the paths back to back in each
    repeat and taking the median of the per-repeat ratios keeps the ratio fair.
    """
    per: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            per[name].append(_pass_time(fn, gains))
    return {
        "median_s": {name: statistics.median(v) for name, v in per.items()},
        "ratios": {
            name: statistics.median(b / a for a, b in zip(per["affine"], v, strict=True))
            for name, v in per.items()
            if name != "affine"
        },
    }


def relinearise_analytic(model: Model) -> Callable[[np.ndarray], float]:
    def f(k: np.ndarray) -> float:
        plant = linear_plant(model, "viscous")
        P, D = MomentumController(model, MBCGains.from_array(k)).jacobians()
        return objective(plant.closed_loop(P, D), P, D, CFG).J

    return f


def relinearise_numerical(model: Model) -> Callable[[np.ndarray], float]:
    plant = Plant(model, PlantOptions(coulomb=False))
    x0 = np.concatenate([Q0, np.zeros(3)])

    def f(k: np.ndarray) -> float:
        ctl = MomentumController(model, MBCGains.from_array(k))
        X = np.tile(x0.astype(complex), (6, 1)) + 1j * 1e-30 * np.eye(6)  # all six columns at once
        q, qd = X[:, :3], X[:, 3:]
        F = np.concatenate([qd, plant.accel(q, qd, ctl.torques(q, qd))], axis=1)
        A = (F.imag / 1e-30).T
        P, D = ctl.jacobians()
        return objective_terms(np.linalg.eigvals(A), P, D, CFG).J

    return f


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=100, help="starts of the timed MBC synthesis (default 100)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--n", type=int, default=2000, help="gain vectors per evaluation pass")
    ap.add_argument("--skip-synthesis", action="store_true")
    args = ap.parse_args()

    model = load_model(PAPER / "model.yaml")
    problem = MBCProblem.build(model, "viscous", CFG)
    rng = np.random.default_rng(0)
    gains = mbc_proposal(problem, (-100.0, 100.0)).draw(rng, args.n)
    gains = np.clip(gains, -100, 100)

    # the three paths agree on J before they are timed
    k = np.array([-25.8, -0.38, 1.9, -13.2, 0.0, 1.1, 2.8, 19.4])
    ref = analyze(model, MomentumController(model, MBCGains.from_array(k)), AnalyzeConfig()).terms.J
    for name, fn in (
        ("affine", problem.value),
        ("analytic", relinearise_analytic(model)),
        ("numerical", relinearise_numerical(model)),
    ):
        assert abs(fn(k) - ref) <= 1e-8 * ref, (name, fn(k), ref)

    fns = {"affine": problem.value, "analytic": relinearise_analytic(model), "numerical": relinearise_numerical(model)}
    m = _interleaved(fns, gains, args.repeats)
    sec = m["median_s"]
    print(f"objective evaluations per second (median of {args.repeats} interleaved repeats, {args.n} gain vectors):")
    labels = {
        "affine": "affine A(k) (synthesize)",
        "analytic": "re-linearise, analytic (plant + Eq. 16)",
        "numerical": "re-linearise, complex-step nonlinear",
    }
    for name, label in labels.items():
        print(f"  {label:<42} {1 / sec[name]:10.0f} /s  ({1e6 * sec[name]:6.1f} us)")
    print(f"  ratio affine vs analytic re-linearise:  {m['ratios']['analytic']:5.1f}x (median of per-repeat ratios)")
    print(f"  ratio affine vs numerical re-linearise: {m['ratios']['numerical']:5.1f}x (median of per-repeat ratios)")

    if args.skip_synthesis:
        return
    cfg: Any = load(SynthesisConfig, PAPER / "synthesize_mbc.yaml", [f"starts={args.starts}"])
    with make_executor(args.workers) as ex:
        t0 = time.perf_counter()
        res = synthesize(model, "mbc", cfg, seed=0, executor=ex)
        wall = time.perf_counter() - t0
    t = res.chosen.terms
    paper = ref
    print(
        f"default MBC synthesis (configs/paper/synthesize_mbc.yaml, seed 0, {args.starts} starts, "
        f"annealing maxiter {cfg.annealing.maxiter}, {ex.description}): {wall:.1f} s wall"
    )
    evals = sum(s.evaluations for s in res.starts)
    print(f"  {evals} objective evaluations, {res.samples_drawn} candidates sampled, {res.n_feasible} feasible ends")
    lowest = min(st.J for st in res.starts)
    print(
        f"  chosen J = {t.J:.4f} ({cfg.selection}; lowest of the starts {lowest:.4f}; paper Eq. 22 gains: "
        f"{paper:.4f}), stable: {res.stable}, feasible: {res.chosen.ok}"
    )
    if res.screen is not None:
        print(f"  nonlinear screen: {int(res.screen.passed.sum())} of {len(res.starts)} pass")
    if args.starts != 100:
        print(f"  extrapolated to 100 starts (linear in starts): {wall * 100 / args.starts:.0f} s -- an estimate")


if __name__ == "__main__":
    main()
