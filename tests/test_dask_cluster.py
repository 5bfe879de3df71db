"""A real Dask deployment on the loopback interface: ``dask scheduler`` and two ``dask worker`` processes.

``LocalCluster(processes=False)`` (the other Dask tests) keeps every task in the test's process, so it
cannot show that the tasks serialise, that a worker in another process imports the package and its
compiled kernel, or that a lost worker is survived.  Here the commands run as a user runs them on a
cluster (``orthosis ... --dask ADDRESS`` in its own process), and each artefact must equal the
in-process run's dataset for dataset (the solver's wall times aside).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import h5py
import numpy as np
import pytest

distributed = pytest.importorskip("distributed", reason="dask.distributed is the optional 'cluster' extra")

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"
BIN = Path(sys.executable).parent
#: waits for an event (the scheduler file, two workers, a progress line), not a wall-clock pause
EVENT_TIMEOUT_S = 180


def _orthosis(*args: str) -> list[str]:
    return [sys.executable, "-m", "orthosis_cli", *args]


class Cluster:
    """A scheduler and two single-threaded workers, each in its own process group (so a kill takes the nanny too)."""

    def __init__(self, folder: Path) -> None:
        self.file = folder / "scheduler.json"
        common = {"cwd": folder, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "start_new_session": True}
        dask = str(BIN / "dask")
        self.scheduler = subprocess.Popen(
            [
                dask,
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
                str(self.file),
            ],
            **common,  # type: ignore[call-overload]
        )
        deadline = time.monotonic() + EVENT_TIMEOUT_S
        while not (self.file.exists() and self.file.stat().st_size > 0):
            assert self.scheduler.poll() is None, "the scheduler ended"
            assert time.monotonic() < deadline, "no scheduler file"
            time.sleep(0.05)
        self.address = json.loads(self.file.read_text())["address"]
        worker = [dask, "worker", "--scheduler-file", str(self.file), "--nthreads", "1", "--no-dashboard"]
        self.workers = [subprocess.Popen([*worker, "--name", f"w{i}"], **common) for i in range(2)]  # type: ignore[call-overload]
        with distributed.Client(self.address, timeout="60s") as client:
            client.wait_for_workers(2, timeout=EVENT_TIMEOUT_S)

    def kill_worker(self, i: int) -> None:
        os.killpg(self.workers[i].pid, signal.SIGKILL)
        self.workers[i].wait()

    def close(self) -> None:
        for p in [*self.workers, self.scheduler]:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in [*self.workers, self.scheduler]:
            try:
                p.wait(timeout=EVENT_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[Cluster]:
    c = Cluster(tmp_path)
    try:
        yield c
    finally:
        c.close()


def datasets(path: Path) -> dict[str, np.ndarray]:
    """Every dataset of an artefact but the solver's wall times (``*seconds*``)."""
    out: dict[str, np.ndarray] = {}

    def visit(name: str, obj: object) -> None:
        if isinstance(obj, h5py.Dataset) and "seconds" not in name:
            out[name] = obj[()]

    with h5py.File(path, "r") as fh:
        fh.visititems(visit)
    return out


def assert_same(a: Path, b: Path) -> None:
    da, db = datasets(a), datasets(b)
    assert sorted(da) == sorted(db)
    for k in da:
        x, y = np.asarray(da[k]), np.asarray(db[k])
        assert x.dtype == y.dtype and x.shape == y.shape, k
        assert x.tobytes() == y.tobytes(), f"{a.name} and {b.name} differ in {k}"


def run(args: list[str]) -> None:
    res = subprocess.run(args, capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr


SMALL_GRID = ["--set", "grid.knee_points=3", "--set", "grid.hip_points=4"]
JOBS = {
    "viability": [
        *["viability", "--model", str(PAPER / "model.yaml"), "--controller", str(PAPER / "mbc.yaml")],
        *["--config", str(PAPER / "viability.yaml"), *SMALL_GRID, "--set", "chunk_cells=2"],
    ],
    "robustness": [
        *["robustness", "--model", str(PAPER / "model.yaml"), "--controller", str(PAPER / "mbc.yaml")],
        *["--config", str(PAPER / "robustness.yaml"), "--set", "grid.knee_points=2", "--set", "grid.hip_points=2"],
        *["--set", "duration_s=1.0"],
    ],
    "design": [
        *["synthesize", "--model", str(PAPER / "model.yaml"), "--type", "linear", "--objective", "viability"],
        *["--config", str(PAPER / "design_lqr.yaml"), "--set", "grid.knee_points=2", "--set", "grid.hip_points=2"],
        *["--set", "duration_s=0.5", "--set", "cma.max_generations=2", "--set", "cma.popsize=4"],
        *["--set", "cma.restarts=0", "--set", "pareto.enabled=false", "--set", "held_out.enabled=false"],
    ],
    "savable": [
        *["savable", "--model", str(PAPER / "model.yaml"), "--config", str(PAPER / "savable.yaml")],
        *["--set", "grid.knee_points=2", "--set", "grid.hip_points=1", "--set", "chunk_cells=1"],
    ],
}


@pytest.mark.slow  # about a minute: the savable map's two cells (about 10 s each, twice) dominate
def test_a_map_robustness_run_design_and_savable_map_on_worker_processes_equal_the_in_process_runs(
    cluster: Cluster, tmp_path: Path
) -> None:
    for name, args in JOBS.items():
        local, remote = tmp_path / f"{name}_local.h5", tmp_path / f"{name}_dask.h5"
        t0 = time.perf_counter()
        run(_orthosis(*args, "--workers", "1", "--out", str(local)))
        t1 = time.perf_counter()
        run(_orthosis(*args, "--dask", cluster.address, "--out", str(remote)))
        print(f"{name}: in-process {t1 - t0:.1f} s, on the cluster {time.perf_counter() - t1:.1f} s")
        assert_same(local, remote)


@pytest.mark.slow
def test_a_worker_killed_mid_map_leaves_the_map_complete_and_equal_to_the_in_process_one(
    cluster: Cluster, tmp_path: Path
) -> None:
    # one cell a task: 429 tasks, so the kill lands while most are still to run on the worker left
    args = [
        *["viability", "--model", str(PAPER / "model.yaml"), "--controller", str(PAPER / "mbc.yaml")],
        *["--config", str(PAPER / "viability.yaml"), "--set", "chunk_cells=1"],
    ]
    local, remote = tmp_path / "local.h5", tmp_path / "dask.h5"
    run(_orthosis(*args, "--workers", "1", "--out", str(local)))
    proc = subprocess.Popen(
        _orthosis(*args, "--dask", cluster.address, "--out", str(remote)),
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stderr is not None
    done_at_kill = None
    after_kill = []
    for line in proc.stderr:
        if "chunks:" not in line:
            continue
        done = int(line.split("chunks:")[1].split("/")[0])
        if done_at_kill is None and done > 0:
            cluster.kill_worker(1)
            done_at_kill = done
        elif done_at_kill is not None:
            after_kill.append(done)
    assert proc.wait(timeout=EVENT_TIMEOUT_S) == 0
    assert done_at_kill is not None and done_at_kill < 429, "the map ended before a worker could be killed"
    assert after_kill and max(after_kill) == 429, "no chunk completed after the kill"
    assert_same(local, remote)
