"""One way to run a batch of compiled closed-loop runs: rows cut into fixed tasks, on any executor.

A campaign (a viability map, a robustness run, a design's candidates) is a set of *rows*: row ``i``
starts at ``X0[i]`` and runs the plant ``P[pi[i]]`` under the controller ``C[ci[i]]`` and the
perturbation ``R[ri[i]]`` (:func:`~orthosis_cli.sim.kernel.run_cells`).  :func:`cut` slices the rows
into tasks of a fixed size, whatever the executor, and a cell's result does not depend on the batch
it ran in, so a campaign gives the same numbers bit for bit on one thread, two processes or a Dask
cluster.  Each :class:`RowsTask` carries only the plants, controllers and perturbations its rows use,
so that what is sent to a worker does not grow with the campaign.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.parallel import SerialExecutor, ordered
from orthosis_cli.sim import kernel, sampled

Array = NDArray[Any]


def n_tasks(n_rows: int, rows_per_task: int) -> int:
    """The number of tasks ``n_rows`` rows are cut into.

    Parameters
    ----------
    n_rows : int
        The rows.
    rows_per_task : int
        Rows per task.
    """
    return -(-n_rows // rows_per_task)


def cut(n_rows: int, rows_per_task: int, only: Iterable[int] | None = None) -> list[tuple[int, slice]]:
    """``(task index, slice of the rows)`` for each task, in index order (default: every task).

    Parameters
    ----------
    n_rows : int
        The rows.
    rows_per_task : int
        Rows per task (fixed by the campaign, never by the executor).
    only : iterable of int, optional
        Just these tasks (a shard, or what a resume has left).
    """
    todo = range(n_tasks(n_rows, rows_per_task)) if only is None else only
    return [(k, slice(k * rows_per_task, min((k + 1) * rows_per_task, n_rows))) for k in todo]


@dataclass(frozen=True)
class RowsTask:
    """Some rows and what they run, indices local to the task (picklable, for process and Dask workers)."""

    index: int
    X0: Array
    P: Array
    C: Array
    R: Array
    pi: Array
    ci: Array
    ri: Array
    settings: Array
    #: a sampled law (the MPC), run period by period (:mod:`orthosis_cli.sim.sampled`); ``C`` is then empty
    law: Any = None

    @classmethod
    def of(
        cls,
        index: int,
        rows: slice,
        X0: Array,
        P: Array,
        C: Array,
        R: Array,
        pi: Array,
        ci: Array,
        ri: Array,
        settings: Array,
        law: Any = None,
    ) -> RowsTask:
        """The task of ``rows`` of a campaign, with only the plants, controllers and perturbations they use.

        Parameters
        ----------
        index : int
            The task's index.
        rows : slice
            Its rows.
        X0 : ndarray
            Every row's initial state (n, 6).
        P, C, R : ndarray
            The campaign's packed plants, controllers and perturbations.
        pi, ci, ri : ndarray
            Every row's plant, controller and perturbation (n,).
        settings : ndarray
            The engine's settings.
        law : Controller, optional
            A sampled law, which the rows run instead of ``C``.
        """
        used = []
        for table, idx in ((P, pi), (C, ci), (R, ri)):
            u, local = np.unique(np.asarray(idx[rows]), return_inverse=True)
            used.append((table[u], local.reshape(-1).astype(np.int64)))
        (Pu, pl), (Cu, cl), (Ru, rl) = used
        return cls(index, np.ascontiguousarray(X0[rows]), Pu, Cu, Ru, pl, cl, rl, settings, law)


def run_rows(task: RowsTask) -> Array:
    """Kernel result rows of one task (:data:`~orthosis_cli.sim.kernel.CELL_FIELDS`).

    Parameters
    ----------
    task : RowsTask
        The rows and what they run.
    """
    if task.law is not None:
        return sampled.cells(task.law, task.P, task.X0, task.settings, task.R, task.pi, task.ri)
    return kernel.run_cells(task.X0, task.P, task.C, task.pi, task.ci, task.settings, task.R, task.ri)


def run(tasks: Sequence[RowsTask], executor: Any = None) -> list[Array]:
    """Every task's result rows, in the order of ``tasks``.

    Parameters
    ----------
    tasks : sequence of RowsTask
        The tasks.
    executor : Executor, optional
        A :mod:`orthosis_cli.parallel` executor (default: in-process).
    """
    ex = executor if executor is not None else SerialExecutor()
    return ordered(ex.imap_unordered(run_rows, tasks), len(tasks))


def nominal(n_rows: int) -> tuple[Array, Array]:
    """The perturbation table of unperturbed rows and every row's index into it.

    Parameters
    ----------
    n_rows : int
        The rows.
    """
    return kernel.NO_PERTURBATION[None, :], np.zeros(n_rows, dtype=np.int64)
