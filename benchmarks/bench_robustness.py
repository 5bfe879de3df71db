"""Robustness: tasks per second per criterion against nominal runs, 1 -> 2 workers, and the default run.

Run: ``.venv/bin/python benchmarks/bench_robustness.py [--quick]``

A task is one crouch-to-stand of Sect. 4.1 (5 s, 1 ms RK4 on the compiled engine) under one
perturbation.  The baseline, measured in the same run, is the same number of nominal runs (no
perturbation), so each criterion's ratio says what its perturbation costs: a delay or a push must not
fall back to a Python loop per step.  Then the whole task list of ``configs/paper/robustness.yaml``
on 1 and on 2 threads.  Without ``--quick`` it also times the default ``orthosis robustness`` run
end to end (a fresh process, as a user runs it).
"""

from __future__ import annotations

from orthosis_cli.parallel import single_threaded_blas

single_threaded_blas()

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from orthosis_cli.config import load
from orthosis_cli.control.controllers import load_controller
from orthosis_cli.model.io import load_model
from orthosis_cli.parallel import SerialExecutor, ThreadExecutor
from orthosis_cli.sim import kernel
from orthosis_cli.sim import robustness as rb

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"


def timed(rows: rb.Rows, c: np.ndarray, s: np.ndarray, cfg: rb.RobustnessConfig, ex: object, repeat: int) -> float:
    """The median wall time of running ``rows``."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        rb.run_chunks(rows, c, s, cfg.chunk_rows, ex)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="skip the end-to-end run")
    ap.add_argument("--controller", default="lqr", choices=("lqr", "mbc"))
    args = ap.parse_args()
    model = load_model(PAPER / "model.yaml")
    cfg = load(rb.RobustnessConfig, PAPER / "robustness.yaml")
    # no early stop: every run lasts the full 5 s, so that criteria compare at equal work
    cfg = replace(cfg, engine=replace(cfg.engine, early_stop=False))
    ctl = load_controller(PAPER / f"{args.controller}.yaml", model)
    c = kernel.pack_controller(ctl)
    s = rb.settings_of(cfg)
    X0 = rb.task_cells(model, cfg)
    tasks = rb.build_tasks(model, cfg, 0, None)
    print(f"load average at start: {os.getloadavg()[0]:.2f}; kernel lanes {kernel.LANES}; {len(tasks)} tasks")
    nominal = rb.Task("nominal", 0, 0, 0.0, tasks[0].plant, kernel.perturbation(), "none")
    with SerialExecutor() as ex:
        n = 64
        base = timed(rb.Rows.of([nominal] * n, X0), c, s, cfg, ex, 3) / n
        print(f"nominal: {1 / base:.0f} tasks/s ({1e3 * base:.2f} ms/task, 1 thread, median of 3 x {n})")
        for crit in rb.CRITERIA:
            sel = [t for t in tasks if t.criterion == crit]
            if not sel:
                continue
            sel = (sel * (n // len(sel) + 1))[:n]
            per = timed(rb.Rows.of(sel, X0), c, s, cfg, ex, 3) / n
            print(f"{crit:>12}: {1 / per:.0f} tasks/s, {per / base:.2f}x the nominal run's cost")
    rows = rb.Rows.of(tasks, X0)
    rate = {}
    for workers in (1, 2):
        ex2 = SerialExecutor() if workers == 1 else ThreadExecutor(workers)
        with ex2:
            rate[workers] = len(tasks) / timed(rows, c, s, cfg, ex2, 3)
        print(f"all {len(tasks)} tasks on {workers} thread(s): {rate[workers]:.0f} tasks/s (median of 3)")
    print(f"1 -> 2 threads: {rate[2] / rate[1]:.2f}x")
    if not args.quick:
        exe = Path(sys.executable).with_name("orthosis")
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [str(exe), "robustness", "--model", str(PAPER / "model.yaml"), "--controller",
                   str(PAPER / f"{args.controller}.yaml"), "--config", str(PAPER / "robustness.yaml"),
                   "--out", str(Path(tmp) / "rob.h5"), "--workers", "2", "--overwrite"]  # fmt: skip
            walls = []
            for _ in range(3):
                t0 = time.perf_counter()
                subprocess.run(cmd, check=True, capture_output=True)
                walls.append(time.perf_counter() - t0)
            print(f"default orthosis robustness run ({len(tasks)} tasks, 2 workers, whole process): "
                  f"{statistics.median(walls):.2f} s (median of 3)")  # fmt: skip
            walls = []
            for _ in range(3):
                t0 = time.perf_counter()
                subprocess.run([*cmd, "--map"], check=True, capture_output=True)
                walls.append(time.perf_counter() - t0)
            med = statistics.median(walls)
            print(f"... with --map (13 x 33 cells x {cfg.map.draws} draws): {med:.2f} s (median of 3)")
    print(f"load average at the end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
