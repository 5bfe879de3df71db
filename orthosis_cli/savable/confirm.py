"""Confirmed infeasibility: the cells IPOPT called infeasible, solved again from other starts.

IPOPT's ``Infeasible_Problem_Detected`` is a local verdict: from the one or two initial guesses a
cell was given (its solved neighbour in the chunk, the cold guess), it reached a point of locally
minimal infeasibility.  A whole map gives better guesses.  Each infeasible cell is solved again on
the exact thresholds

1. from the optimum of each savable cell next to it on the grid (knee -, knee +, hip -, hip +), and
2. from the run of the controller (``--confirm-with``) that stays viable longest from that start,
   on the savable plant with its torques saturated at the limit,

in that order, each start within ``confirm.max_iter`` IPOPT iterations.  The first optimum whose
replay passes (with the back-off margins and mesh refinement of every other cell) makes the cell
savable.  An optimum none of whose replays passes makes it unverified: a feasible point exists, so it
is not infeasible.  A cell no start finds an optimum for stays infeasible, now confirmed from every
start tried.  The candidates are the first pass's optima, whatever the confirmation finds, so the
result does not depend on the order the cells are confirmed in or on the workers.

``/confirmation`` of the map records each cell's result (:data:`CONFIRMATION_NAMES`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.control.controllers import Controller
from orthosis_cli.model import Model
from orthosis_cli.model.plant import Plant
from orthosis_cli.savable.cells import (
    INFEASIBLE_CODE,
    SAVABLE,
    UNVERIFIED,
    cached_transcription,
    verify_optimum,
    write_cell,
)
from orthosis_cli.savable.config import SavableConfig
from orthosis_cli.sim import kernel, sampled

Array = NDArray[Any]

#: ``/confirmation`` codes: what confirming each cell found
NOT_INFEASIBLE, CONFIRMED, FROM_NEIGHBOUR, FROM_CONTROLLER, OPTIMUM_UNVERIFIED, NO_OTHER_START = range(6)
CONFIRMATION_NAMES = (
    "not_infeasible",  # the first pass did not call it infeasible
    "confirmed_infeasible",  # no start tried found an optimum
    "savable_from_neighbour",  # a neighbour's optimum led to one the replay confirms
    "savable_from_controller",  # a controller's run did
    "unverified",  # an optimum was found, but no replay of it passed
    "no_other_start",  # infeasible, and neither a savable neighbour nor a controller to start from
)
#: the grid neighbours tried, in order: (hip step, knee step)
NEIGHBOURS = ((0, -1), (0, 1), (-1, 0), (1, 0))


@dataclass(frozen=True)
class Start:
    """One initial guess for a cell: a trajectory (times, states, torques) and where it came from."""

    source: int  # FROM_NEIGHBOUR or FROM_CONTROLLER
    label: str
    t: Array
    x: Array
    u: Array


@dataclass(frozen=True)
class ConfirmTask:
    """One infeasible cell and its starts (picklable, for workers)."""

    index: int
    cell: int
    x0: Array
    model: Model
    cfg: SavableConfig
    starts: tuple[Start, ...]


def confirm_cell(task: ConfirmTask) -> tuple[int, dict[str, Any]]:
    """Solve one infeasible cell again from each of its starts: ``(task index, result)``.

    The result holds the cell's new outcome, its ``/confirmation`` code, the label of the start that
    decided it (``""`` if none did), the IPOPT iterations and seconds spent, and a savable cell's
    optimum on the map's mesh with its replay.

    Parameters
    ----------
    task : ConfirmTask
        The cell.
    """
    tr = cached_transcription(task.model, task.cfg)
    cap = task.cfg.confirm.max_iter
    iterations, seconds = 0, 0.0
    unverified: tuple[Any, Any, str] | None = None
    for start in task.starts:
        sol = tr.solve(task.x0, tr.guess_from(start.t, start.x, start.u), backoff=False, max_iter=cap)
        iterations += sol.iterations
        seconds += sol.seconds
        if not sol.succeeded:
            continue
        ok, kept, rep, it, sec = verify_optimum(tr, task.x0, sol)
        iterations += it
        seconds += sec
        if ok:
            res = {"outcome": SAVABLE, "confirmation": start.source, "by": start.label, "solution": kept, "replay": rep}
            return task.index, res | {"iterations": iterations, "seconds": seconds, "status": kept.status}
        if unverified is None:
            unverified = (kept, rep, start.label)
    if unverified is not None:
        sol, rep, by = unverified
        res = {"outcome": UNVERIFIED, "confirmation": OPTIMUM_UNVERIFIED, "by": by, "solution": sol, "replay": rep}
        return task.index, res | {"iterations": iterations, "seconds": seconds, "status": sol.status}
    res = {"outcome": INFEASIBLE_CODE, "confirmation": CONFIRMED, "by": "", "solution": None, "replay": None}
    return task.index, res | {"iterations": iterations, "seconds": seconds, "status": None}


def viable_until(rec: Array, cfg: SavableConfig, heel: float, toe: float, dt: float) -> float:
    """How long a recorded run stays free of failure on the savable thresholds, s (the horizon if throughout).

    Parameters
    ----------
    rec : ndarray
        A :func:`~orthosis_cli.sim.kernel.run_trajectory` record of every step.
    cfg : SavableConfig
        The thresholds.
    heel, toe : float
        The support region, m.
    dt : float
        The record's step, s.
    """
    th = cfg.thresholds
    dev = np.abs(rec[:, :3] - np.array([math.pi / 2, 0.0, 0.0])).max(axis=-1)
    zmp = rec[:, kernel.REC_FIELDS.index("zmp")]
    failed = (
        (rec[:, 1] >= math.radians(th.hyperextension_deg))
        | (zmp < heel)
        | (zmp > toe)
        | (dev > math.radians(th.destabilised_deg))
    )
    if cfg.speed_limit_deg_s is not None:
        failed |= np.abs(rec[:, 4:6]).max(axis=-1) > math.radians(cfg.speed_limit_deg_s)
    hit = np.nonzero(failed)[0]
    return float(hit[0] * dt) if hit.size else float((rec.shape[0] - 1) * dt)


def controller_start(model: Model, cfg: SavableConfig, controllers: dict[str, Controller], x0: Array) -> Start | None:
    """The run, from ``x0``, of the controller that stays viable longest (the first named of equals).

    Each runs on the savable plant with its torques saturated at the limit, at the replay's step, for
    the horizon.

    Parameters
    ----------
    model : Model
        The model.
    cfg : SavableConfig
        Plant, horizon, thresholds and limits.
    controllers : dict
        The controllers by label.
    x0 : ndarray
        The start (6,).
    """
    if not controllers:
        return None
    plant = Plant(model, replace(cfg.plant, torque_limit_nm=cfg.torque_limit_nm))
    p = kernel.pack_plant(plant)
    a = model.params.assumptions
    dt = cfg.replay.dt_s
    n_steps = round(cfg.duration_s / dt)
    best: tuple[float, str, Array] | None = None
    for label, ctl in controllers.items():
        if sampled.is_sampled(ctl):
            rec = sampled.run(ctl, p, x0, dt, n_steps)
        else:
            C, ci = kernel.pack_for_starts(ctl, x0[None, :])
            rec = kernel.run_trajectory(x0, p, C[ci[0]], dt, n_steps, 1)
        until = viable_until(rec, cfg, a.support_heel_m, a.support_toe_m, dt)
        if best is None or until > best[0]:
            best = (until, label, rec)
    assert best is not None
    until, label, rec = best
    u = rec[:, kernel.REC_FIELDS.index("u2") : kernel.REC_FIELDS.index("u3") + 1]
    t = np.arange(rec.shape[0]) * dt
    return Start(FROM_CONTROLLER, f"{label} (viable {until:.2f} s)", t, rec[:, :6].copy(), u.copy())


def tasks(
    model: Model,
    cfg: SavableConfig,
    X0: Array,
    flat: dict[str, Array],
    shape: tuple[int, int],
    mesh: Array,
    controllers: dict[str, Controller],
) -> list[ConfirmTask]:
    """The confirmation tasks of a whole map's first pass: one per infeasible cell that has a start.

    Parameters
    ----------
    model : Model
        The model.
    cfg : SavableConfig
        The map's config.
    X0 : ndarray
        Every cell's start, flat (c = i_hip * knee_points + j_knee).
    flat : dict
        The first pass's flat per-cell results (``outcome``, ``x``, ``u``).
    shape : (int, int)
        (hip points, knee points).
    mesh : ndarray
        The map's interval boundaries (its trajectories' times).
    controllers : dict
        ``--confirm-with`` controllers by label.
    """
    nh, nk = shape
    outcome = flat["outcome"]
    out: list[ConfirmTask] = []
    for c in np.nonzero(outcome == INFEASIBLE_CODE)[0]:
        i, j = divmod(int(c), nk)
        starts: list[Start] = []
        if cfg.confirm.neighbours:
            for di, dj in NEIGHBOURS:
                ii, jj = i + di, j + dj
                if 0 <= ii < nh and 0 <= jj < nk and outcome[ii * nk + jj] == SAVABLE:
                    n = ii * nk + jj
                    starts.append(Start(FROM_NEIGHBOUR, f"neighbour {n}", mesh, flat["x"][n], flat["u"][n]))
        from_ctl = controller_start(model, cfg, controllers, X0[c])
        if from_ctl is not None:
            starts.append(from_ctl)
        if starts:
            out.append(ConfirmTask(len(out), int(c), X0[c], model, cfg, tuple(starts)))
    return out


def apply(flat: dict[str, Array], results: list[tuple[ConfirmTask, dict[str, Any]]], mesh: Array) -> dict[str, int]:
    """Write the confirmation's results into the flat per-cell results; the counts of each kind.

    Parameters
    ----------
    flat : dict
        The map's flat per-cell results, updated in place (``confirmation`` added).
    results : list
        Each task with its :func:`confirm_cell` result.
    mesh : ndarray
        The map's interval boundaries.
    """
    from orthosis_cli.savable.transcription import status_code

    conf = np.where(flat["outcome"] == INFEASIBLE_CODE, NO_OTHER_START, NOT_INFEASIBLE).astype(np.int8)
    flat["confirmation"] = conf
    for task, r in results:
        c = task.cell
        conf[c] = r["confirmation"]
        flat["iterations"][c] += r["iterations"]
        flat["solve_seconds"][c] += r["seconds"]
        flat["outcome"][c] = r["outcome"]
        if r["status"] is not None:
            flat["solver_status"][c] = status_code(r["status"])
        if r["solution"] is not None:
            write_cell(flat, c, r["solution"], r["replay"], r["outcome"] == SAVABLE, mesh)
    return {
        "cells": len(results),
        "starts": sum(len(t.starts) for t, _ in results),
        **{name: int(np.count_nonzero(conf == k)) for k, name in enumerate(CONFIRMATION_NAMES) if k},
    }
