"""CMA-ES (pycma) over a box, a generation's candidates scored together, with IPOP or BIPOP restarts.

pycma's ``fmin2`` runs the strategy: its ``parallel_objective`` hands over a whole generation, which
the objective scores in one batch on the executor, and its ``callback`` sees every generation (the
history, and the place where Ctrl-C is taken).  pycma draws from numpy's global generator, which it
seeds from ``options["seed"]``; the same seed gives the same run, and since a generation's scores do
not depend on how many workers computed them, the same gains for any number of workers.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.config import positive, require

Array = NDArray[Any]


@dataclass(frozen=True)
class CMAConfig:
    """pycma's settings for a design run (in the box scaled to [-1, 1]).

    ``popsize`` is the first run's population; IPOP doubles it at every restart, BIPOP
    alternates that with short runs of small populations.  ``max_generations`` bounds each
    run, ``max_evaluations`` the whole (restarts included).
    """

    popsize: int = 16
    sigma0: float = 0.25
    max_generations: int = 40
    max_evaluations: int = 4000
    restarts: int = 1
    bipop: bool = False
    tolfun: float = 1e-4

    def __post_init__(self) -> None:
        require(self.popsize >= 2, "popsize", f"must be at least 2, got {self.popsize}")
        # below 1e-6 of the [-1, 1] box the search cannot move (5e-324 failed an assertion inside pycma)
        require(1e-6 <= self.sigma0 <= 2, "sigma0", f"must be in [1e-6, 2] (the box is [-1, 1]), got {self.sigma0}")
        require(self.max_generations >= 1, "max_generations", f"must be at least 1, got {self.max_generations}")
        require(self.max_evaluations >= 1, "max_evaluations", f"must be at least 1, got {self.max_evaluations}")
        require(self.restarts >= 0, "restarts", f"must be >= 0, got {self.restarts}")
        positive(self.tolfun, "tolfun")

    def largest_population(self) -> float:
        """The population of the last IPOP restart (``popsize`` doubled ``restarts`` times), as a float."""
        return float(self.popsize) * 2.0 ** min(self.restarts, 1000)

    def evaluations_bound(self) -> float:
        """At most how many candidates the search evaluates (for the resource guard), as a float.

        pycma checks ``maxfevals`` per run and after a whole generation, and stops restarting once a run
        reaches it; BIPOP's runs of small populations at most double the count.
        """
        total = 0.0
        for r in range(min(self.restarts, 1000) + 1):
            pop = float(self.popsize) * 2.0**r
            total += min(self.max_evaluations + pop, pop * self.max_generations)
            if total == math.inf:
                break
        return 2.0 * total if self.bipop else total


@dataclass
class Generation:
    """One generation: its number (over restarts), the run it belongs to, best and median loss, sigma."""

    generation: int
    run: int
    best: float
    median: float
    sigma: float
    evaluations: int


@dataclass
class CMAResult:
    """The best point (box coordinates in [-1, 1]), its loss, and every generation."""

    y_best: Array
    f_best: float
    history: list[Generation] = field(default_factory=list)
    evaluations: int = 0


def minimise(
    losses: Callable[[list[Array]], list[float]],
    y0: Array,
    cfg: CMAConfig,
    seed: int,
    on_generation: Callable[[Generation], None] | None = None,
) -> CMAResult:
    """Minimise a batch loss over [-1, 1]^n from ``y0``.

    Parameters
    ----------
    losses : callable
        ``losses([y, ...]) -> [f, ...]`` for a generation's points.
    y0 : ndarray
        The start, in box coordinates.
    cfg : CMAConfig
        Population, step size, budgets and restarts.
    seed : int
        pycma's seed (>= 1; the first run uses it, restarts continue its stream).
    on_generation : callable, optional
        Called after every generation; it may raise (Ctrl-C) to stop the run.
    """
    import cma

    history: list[Generation] = []
    state = {"run": 0, "last_iter": 0, "evals": 0}
    # the best over every run (pycma's own result is its last run's)
    best: dict[str, Any] = {"y": np.asarray(y0, dtype=float), "f": math.inf}

    def callback(es: Any) -> None:
        if es.countiter < state["last_iter"]:  # a restart began
            state["run"] += 1
        state["last_iter"] = es.countiter
        fit = np.asarray(es.fit.fit, dtype=float)
        g = Generation(
            generation=len(history) + 1,
            run=state["run"],
            best=float(np.min(fit)) if fit.size else math.nan,
            median=float(np.median(fit)) if fit.size else math.nan,
            sigma=float(es.sigma),
            evaluations=int(state["evals"]),
        )
        history.append(g)
        if on_generation is not None:
            on_generation(g)

    def batch(Y: list[Any]) -> list[float]:
        ys = [np.asarray(y, dtype=float) for y in Y]
        state["evals"] += len(ys)
        fs = [float(v) for v in losses(ys)]
        for y, f in zip(ys, fs, strict=True):
            if f < best["f"]:  # ties keep the earlier point
                best["y"], best["f"] = y.copy(), f
        return fs

    options = {
        "seed": int(seed),
        "popsize": cfg.popsize,
        "bounds": [-1.0, 1.0],
        "maxiter": cfg.max_generations,
        "maxfevals": cfg.max_evaluations,
        "tolfun": cfg.tolfun,
        "verbose": -9,
        "verb_log": 0,
        "verb_disp": 0,
    }
    cma.fmin2(
        None,
        np.asarray(y0, dtype=float),
        cfg.sigma0,
        options,
        parallel_objective=batch,
        restarts=cfg.restarts,
        bipop=cfg.bipop,
        callback=callback,
    )
    return CMAResult(y_best=best["y"], f_best=float(best["f"]), history=history, evaluations=int(state["evals"]))
