r"""The multistart of pole-placement synthesis: one local optimisation from each start.

From each start, simulated annealing (:func:`scipy.optimize.dual_annealing`)
runs inside the gain bounds for the MBC, and a quasi-Newton search (BFGS or
L-BFGS-B) for the LQR weights.

Determinism: every start carries its own child :class:`numpy.random.SeedSequence`
and is a pure function of its :class:`StartTask`; :func:`run_starts` puts the
results back in start order, so the outcome is bit-identical for any executor
and number of workers.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.config import positive, require
from orthosis_cli.control.problems import MBCProblem, Problem
from orthosis_cli.errors import InterruptedRunError
from orthosis_cli.interrupts import deferred_interrupts

Array = NDArray[Any]


@dataclass(frozen=True)
class AnnealingConfig:
    """Options of :func:`scipy.optimize.dual_annealing` for each MBC start (scipy's names)."""

    maxiter: int = 300
    initial_temp: float = 5230.0
    restart_temp_ratio: float = 2e-5
    visit: float = 2.62
    accept: float = -5.0
    maxfun: int = 10_000_000
    local_search: bool = True

    def __post_init__(self) -> None:
        require(self.maxiter >= 1, "maxiter", f"must be >= 1, got {self.maxiter}")
        require(self.maxfun >= 1, "maxfun", f"must be >= 1, got {self.maxfun}")
        require(0.01 < self.initial_temp <= 5e4, "initial_temp", f"must be in (0.01, 5e4], got {self.initial_temp}")
        require(0 < self.restart_temp_ratio < 1, "restart_temp_ratio", "must be in (0, 1)")
        require(1 < self.visit <= 3, "visit", f"must be in (1, 3], got {self.visit}")
        require(-1e4 <= self.accept <= -5, "accept", f"must be in [-1e4, -5], got {self.accept}")


@dataclass(frozen=True)
class LQRConfig:
    """Quasi-Newton search over the 24 log-Cholesky weight variables.

    ``start_range``: starts are drawn uniformly from [-start_range, start_range]^24
    (so each diagonal factor of Q and R lies in [e^-r, e^r]).  ``eps`` is the
    finite-difference step of the gradient.
    """

    method: Literal["BFGS", "L-BFGS-B"] = "BFGS"
    maxiter: int = 200
    gtol: float = 1e-5
    eps: float = 1e-6
    start_range: float = 3.0

    def __post_init__(self) -> None:
        require(self.maxiter >= 1, "maxiter", f"must be >= 1, got {self.maxiter}")
        positive(self.gtol, "gtol")
        positive(self.eps, "eps")
        positive(self.start_range, "start_range")


#: outcome names of the screen, as the viability engine classifies a run (without "no_balanced_ic")


@dataclass(frozen=True)
class StartTask:
    """Everything one start needs (picklable: it travels to worker processes)."""

    index: int
    problem: Problem
    x0: Array
    seed: np.random.SeedSequence
    bounds: tuple[float, float]
    annealing: AnnealingConfig
    lqr: LQRConfig


@dataclass(frozen=True)
class StartResult:
    """Where one start began and ended, its J and whether it ended feasible and stable."""

    index: int
    x0: Array
    x: Array
    J: float
    iterations: int
    evaluations: int
    feasible: bool


def run_start(task: StartTask) -> StartResult:
    """Optimise from one start: annealing for the MBC, quasi-Newton for the LQR.

    Parameters
    ----------
    task : StartTask
        The problem, the start point, its seed and the optimiser settings.
    """
    from scipy.optimize import dual_annealing, minimize

    problem = task.problem
    if isinstance(problem, MBCProblem):
        a = task.annealing
        lo, hi = task.bounds
        res = dual_annealing(
            problem.value,
            bounds=problem.variable_bounds((lo, hi)),
            x0=task.x0,
            maxiter=a.maxiter,
            initial_temp=a.initial_temp,
            restart_temp_ratio=a.restart_temp_ratio,
            visit=a.visit,
            accept=a.accept,
            maxfun=a.maxfun,
            no_local_search=not a.local_search,
            rng=np.random.default_rng(task.seed),
        )
    else:
        q = task.lqr
        opts: dict[str, Any] = {"maxiter": q.maxiter, "gtol": q.gtol, "eps": q.eps}
        res = minimize(problem.value, task.x0, method=q.method, options=opts)
    x = np.asarray(res.x, dtype=float)
    # an optimiser may report its best value; keep the start if it is better than where it ended
    if problem.value(x) > problem.value(task.x0):
        x = task.x0.copy()
    ev = problem.evaluate(x)
    return StartResult(
        index=task.index,
        x0=task.x0,
        x=x,
        J=ev.terms.J,
        iterations=int(getattr(res, "nit", 0)),
        evaluations=int(getattr(res, "nfev", 0)),
        feasible=ev.ok,
    )


#: ``progress(done, total, best_J)`` after every finished start
ProgressFn = Callable[[int, int, float], None]


def run_starts(tasks: Sequence[StartTask], executor: Any, progress: ProgressFn | None = None) -> list[StartResult]:
    """Every start's result in start order, run on ``executor``.

    Ctrl-C and SIGTERM are taken between two finished starts
    (:mod:`orthosis_cli.interrupts`), never inside a callback, and raise
    :class:`~orthosis_cli.errors.InterruptedRunError` (nothing is kept).

    Parameters
    ----------
    tasks : sequence of StartTask
        One per start, indexed 0..n-1.
    executor : Executor
        A :mod:`orthosis_cli.parallel` executor.
    progress : callable, optional
        Called as ``progress(done, total, best_J)``.
    """
    results: list[StartResult | None] = [None] * len(tasks)
    best = math.inf
    done = 0
    with deferred_interrupts() as stop:
        try:
            for done, (i, r) in enumerate(executor.imap_unordered(run_start, tasks), start=1):
                results[i] = r
                best = min(best, r.J)
                if progress is not None:
                    progress(done, len(tasks), best)
                stop.check()
        except KeyboardInterrupt:
            err = InterruptedRunError(
                f"synthesize: interrupted after {done} of {len(tasks)} starts; nothing was written"
            )
            err.exit_code = stop.exit_code
            raise err from None
    starts = [r for r in results if r is not None]
    assert len(starts) == len(tasks)
    return starts
