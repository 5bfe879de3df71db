"""One chunk of a savable map: its cells solved in order, each warm-started from its solved neighbour.

Outcome codes:

=====  ==================  ==============================================================
code   name                meaning
=====  ==================  ==============================================================
0      savable             IPOPT found a feasible optimum and the replay confirms it
1      infeasible          IPOPT stopped at a point of locally minimal infeasibility from
                           every start tried (a local verdict: IPOPT proves nothing globally)
2      undecided           a solver failure or the iteration limit; never counted as either
3      unverified          IPOPT succeeded but the replay did not confirm it (undecided too)
5      no_balanced_ic      Eq. 21 has no admissible ankle angle
=====  ==================  ==============================================================

Code 4 is left free so that ``no_balanced_ic`` has the code it has in a viability map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.model import Model
from orthosis_cli.savable.config import SavableConfig
from orthosis_cli.savable.replay import replay
from orthosis_cli.savable.transcription import INFEASIBLE, Solution, Transcription, status_code

Array = NDArray[Any]

OUTCOME_NAMES = ("savable", "infeasible", "undecided", "unverified", "", "no_balanced_ic")
SAVABLE, INFEASIBLE_CODE, UNDECIDED, UNVERIFIED, _UNUSED, NO_IC = range(6)
NOT_DONE = -1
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


def _transcription(model: Model, cfg: SavableConfig) -> Transcription:
    key = (model.digest(), repr(cfg))
    if key not in _CACHE:
        _CACHE.clear()
        _CACHE[key] = Transcription(model, cfg)
    return _CACHE[key]


def solve_cell(tr: Transcription, x0: Array, warm: Solution | None) -> tuple[int, Solution, Any, int, float]:
    """Solve one start: ``(outcome, the solution kept, its replay or None, total iterations, seconds)``.

    1. The problem with the back-off margins, from the solved neighbour ``warm`` (or the cold guess):
       a confirmed optimum makes the cell savable.
    2. Otherwise, when ``solver.cold_retry`` is set, the problem with the exact thresholds from the
       cold guess.  A confirmed optimum still makes the cell savable; IPOPT's local infeasibility
       here (and in step 1 when that was the verdict there too) makes it infeasible; anything else
       leaves it undecided, or unverified when an optimum failed its replay.

    So an ``infeasible`` verdict is always one on the thresholds themselves, never on the margins.

    Parameters
    ----------
    tr : Transcription
        The NLP.
    x0 : ndarray
        The initial state (6,).
    warm : Solution, optional
        A neighbour's solution to start from.
    """
    attempts: list[tuple[Array | None, bool]] = [(warm.w if warm is not None else None, True)]
    if tr.cfg.solver.cold_retry:
        attempts.append((None, False))
    iterations, seconds = 0, 0.0
    kept: Solution | None = None
    kept_replay = None
    verdicts = []
    for w0, backoff in attempts:
        sol = tr.solve(x0, w0, backoff=backoff)
        iterations += sol.iterations
        seconds += sol.seconds
        if sol.succeeded:
            rep = replay(tr.model, tr.cfg, sol)
            if rep.passed:
                return SAVABLE, sol, rep, iterations, seconds
            verdicts.append(UNVERIFIED)
            kept, kept_replay = sol, rep
        else:
            verdicts.append(INFEASIBLE_CODE if sol.status == INFEASIBLE else UNDECIDED)
            if kept is None or kept_replay is None:
                kept = sol
    assert kept is not None
    if UNVERIFIED in verdicts:
        return UNVERIFIED, kept, kept_replay, iterations, seconds
    # the last attempt is the one on the exact thresholds (or the only one)
    code = INFEASIBLE_CODE if verdicts[-1] == INFEASIBLE_CODE else UNDECIDED
    return code, kept, None, iterations, seconds


def run_chunk(task: ChunkTask) -> tuple[int, dict[str, Array]]:
    """Solve one chunk's cells in order: ``(chunk index, per-cell maps and trajectories)``.

    Parameters
    ----------
    task : ChunkTask
        The chunk.
    """
    tr = _transcription(task.model, task.cfg)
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
        if rep is not None:
            res["replay_defect_deg"][i] = rep.max_defect_deg
            res["replay_knee_deg"][i] = rep.max_knee_deg
            res["replay_zmp_min_m"][i] = rep.zmp_min_m
            res["replay_zmp_max_m"][i] = rep.zmp_max_m
            res["open_loop_divergence_s"][i] = rep.open_loop_divergence_s
        if code == SAVABLE:
            res["effort_nm2s"][i] = sol.effort
            res["peak_torque_nm"][i] = float(np.abs(sol.u).max())
            res["x"][i] = sol.x
            res["u"][i] = sol.u
            warm = sol
    return task.index, res
