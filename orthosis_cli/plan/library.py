"""A plan library from a savable map: one plan (margins, TVLQR) per savable cell, planned in parallel.

Each savable cell's start (the balanced ankle at its knee and hip, as the viability map has it) is
planned as ``orthosis plan`` plans one start (:func:`orthosis_cli.plan.trajectory.plan`, margins
tight first) and its time-varying LQR gains computed (:func:`orthosis_cli.plan.tvlqr.tvlqr`).  A start
no margin level can plan is listed with IPOPT's verdicts and left out.  The library itself, and how a
run picks its plan, is :mod:`orthosis_cli.control.library`.  The numpy check ``orthosis plan`` runs on
one plan is not run here: the library's viability map (the compiled engine, every cell) is its check.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.control.library import PlanLibrary
from orthosis_cli.errors import SynthesisError
from orthosis_cli.model import Model
from orthosis_cli.parallel import SerialExecutor
from orthosis_cli.plan import trajectory, tvlqr
from orthosis_cli.plan.config import PlanConfig
from orthosis_cli.savable.cells import cached_transcription

Array = NDArray[Any]


@dataclass(frozen=True)
class StartTask:
    """One start to plan (picklable, for workers)."""

    index: int
    x0: Array
    model: Model
    cfg: PlanConfig
    #: the savable map's optimum of this start, (t, x, u): a warm start for the first attempt
    optimum: tuple[Array, Array, Array] | None = None


def plan_start(task: StartTask) -> tuple[int, dict[str, Any]]:
    """Plan one start and its gains: ``(index, tables and figures)``, or the reason there is no plan.

    Parameters
    ----------
    task : StartTask
        The start.
    """
    wall = time.perf_counter()
    tr = cached_transcription(task.model, task.cfg.savable())
    warm = None if task.optimum is None else tr.guess_from(*task.optimum)
    try:
        p, sol_tr = trajectory.plan(task.model, task.cfg, task.x0, transcription=tr, warm=warm)
    except SynthesisError as exc:
        return task.index, {"ok": False, "reason": str(exc), "seconds": time.perf_counter() - wall}
    g = tvlqr.tvlqr(task.model, task.cfg, sol_tr, p.solution)  # a refined optimum has its own mesh
    return task.index, {
        "ok": True,
        "t": g.t,
        "x_ref": g.x_ref,
        "u_ref": g.u_ref,
        "K": g.K,
        "K_upright": g.K_upright,
        "level": p.level + 1,
        "solve_seconds": p.solve_seconds,
        "iterations": p.iterations,
        "peak_torque_nm": p.peak_torque_nm,
        "seconds": time.perf_counter() - wall,
    }


@dataclass(frozen=True)
class Built:
    """A library and what its build measured."""

    library: PlanLibrary
    cells: Array  # (n, 2): each plan's (i_hip, j_knee) on the savable map
    seconds: Array  # (n,): wall time of each plan, s
    failed: list[tuple[tuple[int, int], list[float], str]]  # (cell, start deg, reason) of starts without a plan


def build(
    model: Model,
    cfg: PlanConfig,
    X0: Array,
    cells: Sequence[tuple[int, int]],
    source: str,
    executor: Any = None,
    progress: Callable[[int, int], None] | None = None,
    optima: Sequence[tuple[Array, Array, Array] | None] | None = None,
) -> Built:
    """Plan every start of ``X0`` (n, 6) on ``executor`` and stack the plans (in the order of ``X0``).

    Raises :class:`SynthesisError` (exit 6) when no start has a plan.

    Parameters
    ----------
    model : Model
        The model.
    cfg : PlanConfig
        The plan config (every plan shares its knots).
    X0 : ndarray
        The starts, at rest.
    cells : sequence of (int, int)
        Each start's cell on its map, recorded with its plan.
    source : str
        What the starts are (the savable map), for messages.
    executor : Executor, optional
        Where the plans run (this process when omitted).
    progress : callable, optional
        ``progress(done, total)`` after each plan.
    optima : sequence of (t, x, u), optional
        Each start's optimum on its savable map, a warm start for its first attempt.
    """
    ex = executor if executor is not None else SerialExecutor()
    tasks = [StartTask(i, X0[i], model, cfg, None if optima is None else optima[i]) for i in range(X0.shape[0])]
    results: dict[int, dict[str, Any]] = {}
    for done, (_, (i, res)) in enumerate(ex.imap_unordered(plan_start, tasks), start=1):
        results[i] = res
        if progress is not None:
            progress(done, len(tasks))
    ok = [i for i in range(len(tasks)) if results[i]["ok"]]
    deg = np.degrees(X0[:, :3] - np.array([np.pi / 2, 0.0, 0.0]))
    failed = [
        ((int(cells[i][0]), int(cells[i][1])), [float(v) for v in deg[i]], str(results[i]["reason"]))
        for i in range(len(tasks))
        if not results[i]["ok"]
    ]
    if not ok:
        raise SynthesisError(f"{source}: no start has a plan ({len(tasks)} tried); the library would be empty")
    first = results[ok[0]]
    lib = PlanLibrary(
        starts_deg=deg[ok],
        t=first["t"],
        x_ref=np.stack([results[i]["x_ref"] for i in ok]),
        u_ref=np.stack([results[i]["u_ref"] for i in ok]),
        K=np.stack([results[i]["K"] for i in ok]),
        K_upright=first["K_upright"],
        torque_limit_nm=cfg.torque_limit_nm,
        model_sha256=model.digest(),
        source=source,
        margin_level=np.array([results[i]["level"] for i in ok], dtype=np.int64),
    )
    return Built(
        lib,
        np.array([cells[i] for i in ok], dtype=np.int64).reshape(-1, 2),
        np.array([results[i]["seconds"] for i in ok]),
        failed,
    )
