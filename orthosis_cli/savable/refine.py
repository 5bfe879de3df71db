"""Mesh refinement driven by the replay: halve the intervals where the optimum fails it, and solve again.

An optimum the replay rejects usually fails in one to three intervals of the 40: the collocation's
polynomial there is too coarse for the motion (an interval ends 0.1-0.6 deg from where the plant
lands), or the ZMP or the knee crosses its threshold between two collocation points.  The replay
names those intervals (:attr:`~orthosis_cli.savable.replay.ReplayResult.bad_intervals`).  Each round
here splits every one of them in two, builds the transcription on the finer mesh, starts IPOPT from
the rejected optimum written on it (:meth:`~orthosis_cli.savable.transcription.Transcription.guess_refined`)
and replays the new optimum; up to ``collocation.refine_rounds`` rounds.  The problem is the same (the
same constraints, margins and objective); only the collocation's error shrinks where it was too large.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.savable.config import Margins
from orthosis_cli.savable.replay import ReplayResult, replay
from orthosis_cli.savable.transcription import Solution, Transcription

Array = NDArray[Any]


def split(mesh: Array, intervals: tuple[int, ...]) -> Array:
    """``mesh`` with each of ``intervals`` (indices) halved; the old boundaries kept exactly.

    Parameters
    ----------
    mesh : ndarray
        Interval boundaries, s, rising.
    intervals : tuple of int
        The intervals to split.
    """
    k = np.unique(np.asarray(intervals, dtype=int))
    mids = 0.5 * (mesh[k] + mesh[k + 1])
    return np.sort(np.concatenate([mesh, mids]))


@dataclass(frozen=True)
class Refined:
    """The outcome of refinement: the last optimum, its replay, its transcription, and what it cost."""

    solution: Solution
    replay: ReplayResult
    transcription: Transcription
    rounds: int
    iterations: int
    seconds: float


def refine(
    tr: Transcription,
    x0: Array,
    sol: Solution,
    rep: ReplayResult,
    *,
    backoff: bool = True,
    margins: Margins | None = None,
) -> Refined:
    """Refine the mesh where ``sol`` (an optimum of ``tr``) fails its replay ``rep``, until it passes.

    Stops when the replay passes, when it names no interval to refine (the final state outside the band
    is no interval's fault), when IPOPT finds no optimum on the finer mesh (the last optimum is kept), or
    after ``collocation.refine_rounds`` rounds.

    Parameters
    ----------
    tr : Transcription
        The transcription ``sol`` solves.
    x0 : ndarray
        The start (6,).
    sol : Solution
        The optimum the replay rejected.
    rep : ReplayResult
        Its replay.
    backoff, margins
        The margins ``sol`` was solved with (:meth:`Transcription.solve`'s).
    """
    rounds = iterations = 0
    seconds = 0.0
    for _ in range(tr.cfg.collocation.refine_rounds):
        if rep.passed or not rep.bad_intervals:
            break
        finer = Transcription(tr.model, tr.cfg, split(tr.t, rep.bad_intervals))
        new = finer.solve(x0, finer.guess_refined(tr, sol), backoff=backoff, margins=margins)
        rounds += 1
        iterations += new.iterations
        seconds += new.seconds
        if not new.succeeded:
            break
        tr, sol, rep = finer, new, replay(tr.model, tr.cfg, new)
    return Refined(sol, rep, tr, rounds, iterations, seconds)


def on_mesh(sol: Solution, mesh: Array) -> tuple[Array, Array]:
    """``sol``'s states and torques at the boundaries ``mesh``, which its own (refined) mesh contains.

    Parameters
    ----------
    sol : Solution
        A solution on a mesh that refines ``mesh``.
    mesh : ndarray
        The coarser boundaries.
    """
    k = np.searchsorted(sol.t, mesh)
    return sol.x[k], sol.u[k]
