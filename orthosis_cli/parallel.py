"""One executor abstraction for every batch job: in-process, local processes, or a Dask cluster.

Jobs are pure functions of their inputs (seeds travel with the inputs), so the
results do not depend on which executor ran them or in what order tasks
finished.  :meth:`Executor.imap_unordered` yields ``(index, result)`` pairs as
tasks finish; callers put them back in order.

Functions and inputs must be picklable (module-level functions and plain data).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, Protocol, TypeVar

from orthosis_cli.errors import ConfigError

T = TypeVar("T")
R = TypeVar("R")


class Executor(Protocol):
    """What every executor offers: run a function over items, yield results as they finish, and close."""

    #: number of tasks that can run at once
    workers: int
    description: str

    def imap_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[tuple[int, R]]:
        """Yield ``(index, fn(items[index]))`` as each task finishes, in any order.

        Parameters
        ----------
        fn : callable
            The task; a picklable (module-level) function of one item.
        items : sequence
            Its inputs; picklable plain data.
        """

    def close(self) -> None:
        """Release the workers (or the cluster connection)."""

    def __enter__(self) -> Executor: ...

    def __exit__(self, *exc: object) -> None: ...


#: BLAS thread pools are pure overhead on the 6x6 and 12x12 matrices this tool solves, and they fight the
#: worker processes for the cores (a Riccati solve was measured 20x slower with the default pool on a
#: loaded 2-core machine).  Parallelism comes from processes, so BLAS runs single-threaded unless the
#: user has asked otherwise.
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def single_threaded_blas() -> None:
    """Ask for one BLAS thread in this process (effective before numpy loads) and its children."""
    for var in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(var, "1")


def default_workers() -> int:
    """The number of cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class _Base:
    workers = 1
    description = ""

    def __enter__(self) -> Any:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        return None


class SerialExecutor(_Base):
    """Runs tasks in this process, in order (``--workers 1``)."""

    def __init__(self) -> None:
        self.workers = 1
        self.description = "1 process (in-process)"

    def imap_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[tuple[int, R]]:
        """Yield ``(index, fn(item))`` for each item, in order, one at a time.

        Parameters
        ----------
        fn : callable
            The task.
        items : sequence
            Its inputs.
        """
        for i, item in enumerate(items):
            yield i, fn(item)


def _worker_init() -> None:
    """Worker initializer: the parent owns Ctrl-C and SIGTERM, and a worker does not outlive it.

    Ctrl-C and a scheduler's SIGTERM reach the whole process group (SLURM signals
    every process of a job). A worker that died of one would break the pool, and
    the parent would report that instead of the interrupt; so workers ignore
    both, and the parent stops at a safe point and shuts the pool down.  A
    parent killed outright (SIGKILL, the OOM killer) cannot shut anything down,
    and idle pool workers would wait for work for ever: each watches for its
    parent to go and then exits.
    """
    import signal
    import threading
    import time

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="orthosis-parent-watch", daemon=True).start()


class _PoolExecutor(_Base):
    """A local pool (processes or threads); at most ``2 * workers`` tasks are in flight."""

    _pool: Any

    def imap_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[tuple[int, R]]:
        """Yield ``(index, result)`` as tasks finish, submitting more as they do.

        Tasks not yet started when the caller stops iterating (or a task raises) are cancelled.

        Parameters
        ----------
        fn : callable
            The task (for processes: a picklable, module-level function).
        items : sequence
            Its inputs (for processes: picklable).
        """
        pending: dict[Future[R], int] = {}
        it = iter(enumerate(items))
        limit = 2 * self.workers

        def fill() -> None:
            while len(pending) < limit:
                try:
                    i, item = next(it)
                except StopIteration:
                    return
                pending[self._pool.submit(fn, item)] = i

        fill()
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    i = pending.pop(fut)
                    yield i, fut.result()
                fill()
        finally:
            for fut in pending:
                fut.cancel()

    def close(self) -> None:
        """Cancel pending tasks and wait for the running ones (and the workers) to finish."""
        self._pool.shutdown(wait=True, cancel_futures=True)


class LocalExecutor(_PoolExecutor):
    """A pool of local worker processes, for tasks that hold the GIL (Python-level optimisers)."""

    def __init__(self, workers: int) -> None:
        import multiprocessing as mp

        self.workers = workers
        self.description = f"{workers} local processes"
        single_threaded_blas()  # inherited by the spawned workers
        # spawn: workers never inherit locks or open HDF5 handles from the parent
        self._pool = ProcessPoolExecutor(
            max_workers=workers, mp_context=mp.get_context("spawn"), initializer=_worker_init
        )


class ThreadExecutor(_PoolExecutor):
    """A pool of threads in this process, for tasks that spend their time in the compiled kernel.

    The kernel's calls release the GIL, so threads run cells in parallel without the
    cost of starting processes (about a second for two spawned workers) or pickling
    their inputs, and a Ctrl-C needs no worker to be stopped.
    """

    def __init__(self, workers: int) -> None:
        from concurrent.futures import ThreadPoolExecutor

        self.workers = workers
        self.description = f"{workers} threads"
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="orthosis-worker")


class DaskExecutor(_Base):
    """Tasks on an existing Dask cluster through ``dask.distributed``."""

    def __init__(self, address: str) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise ConfigError("--dask needs dask.distributed: pip install 'orthosis-cli[cluster]'") from None
        try:
            self._client = Client(address, timeout="10s")
        except OSError as exc:
            raise ConfigError(f"--dask {address}: cannot reach the scheduler ({exc})") from None
        except ValueError as exc:  # distributed's parse_address: "missing port number in address" ...
            raise ConfigError(
                f"--dask {address}: expected a scheduler address such as tcp://host:8786 ({exc})"
            ) from None
        info = self._client.scheduler_info()
        nthreads = sum(w.get("nthreads", 1) for w in info.get("workers", {}).values())
        self.workers = max(1, nthreads)
        self.description = f"Dask cluster at {address} ({self.workers} threads)"

    def imap_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[tuple[int, R]]:
        """Submit every task to the cluster at once; yield ``(index, result)`` as each completes.

        Tasks still on the cluster when the caller stops iterating are cancelled.

        Parameters
        ----------
        fn : callable
            The task; picklable, and importable on the Dask workers.
        items : sequence
            Its inputs; picklable.
        """
        from distributed import as_completed

        futures = self._client.map(fn, list(items), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in as_completed(futures):
                yield index[fut.key], fut.result()
        finally:
            self._client.cancel(futures)

    def close(self) -> None:
        """Close the connection to the scheduler (the cluster keeps running)."""
        self._client.close()


def make_executor(workers: int | None = None, dask: str | None = None, *, threads: bool = False) -> Executor:
    """The executor for ``--workers N`` or ``--dask ADDRESS`` (not both).

    Parameters
    ----------
    workers : int, optional
        Local workers; 1 runs in-process, ``None`` uses every available core.
    dask : str, optional
        A Dask scheduler's address (``tcp://host:8786``).
    threads : bool
        Local workers are threads (tasks that run in the compiled kernel, which releases
        the GIL) rather than processes.
    """
    if dask and workers is not None:
        raise ConfigError("--workers and --dask: give one (on a cluster, the Dask workers do the work)")
    if dask:
        return DaskExecutor(dask)
    n = default_workers() if workers is None else workers
    if n < 1:
        raise ConfigError(f"--workers: expected at least 1, got {n}")
    if n == 1:
        return SerialExecutor()
    return ThreadExecutor(n) if threads else LocalExecutor(n)


def ordered(results: Iterator[tuple[int, R]], n: int) -> list[R]:
    """Collect ``(index, result)`` pairs into a list in index order.

    Parameters
    ----------
    results : iterator of (int, result)
        What :meth:`Executor.imap_unordered` yields.
    n : int
        The number of tasks.
    """
    out: list[Any] = [None] * n
    for i, r in results:
        out[i] = r
    return out
