"""One chunk of a savable map: its cells solved in order, each warm-started from its solved neighbour.

Outcome codes:

=====  ==================  ==============================================================
code   name                meaning
=====  ==================  ==============================================================
0      savable             IPOPT found a feasible optimum and the replay confirms it
1      infeasible          IPOPT stopped at a point of locally minimal infeasibility from
                           every start tried (a local verdict: IPOPT proves nothing globally)
2      undecided           a solver failure or the iteration limit; never counted as either
3      unverified          IPOPT succeeded but the replay did not confirm it, on the margins
                           and on a refined mesh (undecided too)
5      no_balanced_ic      Eq. 21 has no admissible ankle angle
=====  ==================  ==============================================================

Code 4 is left free so that ``no_balanced_ic`` has the code it has in a viability map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.model import Model
from orthosis_cli.savable.config import SavableConfig
from orthosis_cli.savable.refine import on_mesh, refine
from orthosis_cli.savable.replay import replay
from orthosis_cli.savable.transcription import INFEASIBLE, Solution, Transcription, status_code
from orthosis_cli.sim import verdict

Array = NDArray[Any]

# the outcome codes, defined in sim/verdict.py
OUTCOME_NAMES = verdict.SAVABLE_OUTCOME_NAMES
SAVABLE, INFEASIBLE_CODE, UNDECIDED, UNVERIFIED, NO_IC = (int(c) for c in verdict.SavableOutcome)
NOT_DONE = verdict.NOT_DONE
#: per-cell float maps
CELL_DATASETS = (
    "effort_nm2s",
    "peak_torque_nm",
    "iterations",
    "solve_seconds",
    "replay_defect_deg",
    "replay_knee_deg",
    "replay_zmp_min_m",
    "replay_zmp_max_m",
    "replay_speed_deg_s",
    "open_loop_divergence_s",
)


@dataclass(frozen=True)
class ChunkTask:
    """One chunk: its cells' initial states (NaN q1: no balanced start), the model and the config."""

    index: int
    X0: Array
    model: Model
    cfg: SavableConfig


#: one transcription per process and (model, config): building one takes about a second
_CACHE: dict[tuple[str, str], Transcription] = {}


def cached_transcription(model: Model, cfg: SavableConfig) -> Transcription:
    """The transcription of ``model`` and ``cfg``, built once per process (the last one kept).

    Parameters
    ----------
    model : Model
        The model.
    cfg : SavableConfig
        The savable problem.
    """
    key = (model.digest(), repr(cfg))
    if key not in _CACHE:
        _CACHE.clear()
        _CACHE[key] = Transcription(model, cfg)
    return _CACHE[key]


def verify_optimum(tr: Transcription, x0: Array, sol: Solution) -> tuple[bool, Solution, Any, int, float]:
    """Replay an optimum; if it fails, re-solve with the margins (from it, then cold) and replay those;
    if those fail too, refine the mesh where the replay failed (:mod:`orthosis_cli.savable.refine`).

    From the optimum itself the margin solve takes a fraction of a second; the cold one is slower but
    lands elsewhere more often (on one start of the coarse map it was the only one that passed).  The
    solution kept after refinement is on its own finer mesh.  Returns ``(passed, the solution kept, its
    replay, IPOPT iterations, seconds)``.

    Parameters
    ----------
    tr : Transcription
        The NLP.
    x0 : ndarray
        The start (6,).
    sol : Solution
        An optimum of the problem on the exact thresholds.
    """
    rep = replay(tr.model, tr.cfg, sol)
    if rep.passed:
        return True, sol, rep, 0, 0.0
    iterations, seconds = 0, 0.0
    rejected: tuple[Solution, Any, bool] = (sol, rep, False)  # the optimum to refine, its replay, its back-off
    for w0 in (sol.w, None):
        tight = tr.solve(x0, w0, backoff=True)
        iterations += tight.iterations
        seconds += tight.seconds
        if tight.succeeded:
            rep2 = replay(tr.model, tr.cfg, tight)
            if rep2.passed:
                return True, tight, rep2, iterations, seconds
            if not rejected[2]:
                rejected = (tight, rep2, True)
    r = refine(tr, x0, rejected[0], rejected[1], backoff=rejected[2])
    iterations += r.iterations
    seconds += r.seconds
    if r.replay.passed:
        return True, r.solution, r.replay, iterations, seconds
    return False, sol, rep, iterations, seconds


def solve_cell(tr: Transcription, x0: Array, warm: Solution | None) -> tuple[int, Solution, Any, int, float]:
    """Solve one start: ``(outcome, the solution kept, its replay or None, total iterations, seconds)``.

    1. The problem on the exact thresholds, from the solved neighbour ``warm`` or the cold guess.
    2. An optimum is replayed.  One that fails the replay (an optimum rides its constraints, and the
       replay samples between the collocation points) is solved again with the back-off margins, from
       itself and then from the cold guess, and those are replayed; if none passes, the mesh is refined
       where the replay failed (``collocation.refine_rounds``): savable if any passes, unverified if
       none does.
    3. When step 1 started from a neighbour and found no optimum, and ``solver.cold_retry`` is set,
       steps 1-2 run again from the cold guess, and that decides.

    IPOPT's local infeasibility on the exact thresholds makes a cell infeasible; anything else that
    finds no optimum leaves it undecided.  So the verdict is never one on the margins.

    Parameters
    ----------
    tr : Transcription
        The NLP.
    x0 : ndarray
        The initial state (6,).
    warm : Solution, optional
        A neighbour's solution to start from.
    """
    starts: list[Array | None] = [warm.w if warm is not None else None]
    if warm is not None and tr.cfg.solver.cold_retry:
        starts.append(None)
    iterations, seconds = 0, 0.0
    sol: Solution | None = None
    for w0 in starts:
        sol = tr.solve(x0, w0, backoff=False)
        iterations += sol.iterations
        seconds += sol.seconds
        if sol.succeeded:
            ok, kept, rep, it, sec = verify_optimum(tr, x0, sol)
            iterations += it
            seconds += sec
            return (SAVABLE if ok else UNVERIFIED), kept, rep, iterations, seconds
    assert sol is not None
    code = INFEASIBLE_CODE if sol.status == INFEASIBLE else UNDECIDED
    return code, sol, None, iterations, seconds


def write_cell(res: dict[str, Array], i: int, sol: Solution, rep: Any, savable: bool, mesh: Array) -> None:
    """Cell ``i``'s replay figures and, when it is savable, its effort, peak torque and optimum.

    Parameters
    ----------
    res : dict
        Per-cell maps and trajectories (:data:`CELL_DATASETS`, ``x``, ``u``), written in place.
    i : int
        The cell's index in them.
    sol : Solution
        The solution kept.
    rep : ReplayResult or None
        Its replay (None: no optimum was found).
    savable : bool
        Whether the cell is savable.
    mesh : ndarray
        The map's interval boundaries: a refined optimum is written at them.
    """
    if rep is not None:
        res["replay_defect_deg"][i] = rep.max_defect_deg
        res["replay_knee_deg"][i] = rep.max_knee_deg
        res["replay_zmp_min_m"][i] = rep.zmp_min_m
        res["replay_zmp_max_m"][i] = rep.zmp_max_m
        res["replay_speed_deg_s"][i] = rep.max_speed_deg_s
        res["open_loop_divergence_s"][i] = rep.open_loop_divergence_s
    if savable:
        res["effort_nm2s"][i] = sol.effort
        res["peak_torque_nm"][i] = float(np.abs(sol.u).max())
        res["x"][i], res["u"][i] = on_mesh(sol, mesh)


def run_chunk(task: ChunkTask) -> tuple[int, dict[str, Array]]:
    """Solve one chunk's cells in order: ``(chunk index, per-cell maps and trajectories)``.

    Parameters
    ----------
    task : ChunkTask
        The chunk.
    """
    tr = cached_transcription(task.model, task.cfg)
    n = task.X0.shape[0]
    npts = tr.n + 1
    res: dict[str, Array] = {k: np.full(n, np.nan) for k in CELL_DATASETS}
    res["outcome"] = np.full(n, NO_IC, dtype=np.int8)
    res["solver_status"] = np.full(n, -1, dtype=np.int8)
    res["x"] = np.full((n, npts, 6), np.nan)
    res["u"] = np.full((n, npts, 2), np.nan)
    warm: Solution | None = None
    for i, x0 in enumerate(task.X0):
        if math.isnan(x0[0]):
            continue
        code, sol, rep, iters, secs = solve_cell(tr, x0, warm)
        res["outcome"][i] = code
        res["solver_status"][i] = status_code(sol.status)
        res["iterations"][i] = iters
        res["solve_seconds"][i] = secs
        write_cell(res, i, sol, rep, code == SAVABLE, tr.t)
        # only the cell just before is a neighbour worth starting from: inside a region nothing saves,
        # a cold start is the one attempt, not a second after a stale warm start
        warm = None
        if code == SAVABLE:  # a refined optimum has its own mesh: written on this one for the neighbour
            warm = sol if sol.t.size == tr.t.size else replace(sol, w=tr.guess_from(sol.t, sol.x, sol.u))
    return task.index, res
