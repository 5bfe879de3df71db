"""Savable: IPOPT seconds per start by outcome, 1 -> 2 workers, and (``--full``) the default grid end to end.

Run: ``.venv/bin/python benchmarks/bench_savable.py [--full]``

A start is one trajectory optimisation of ``configs/paper/savable.yaml`` (Radau collocation on the
graded mesh, IPOPT) plus its replay.  The baseline, measured in the same run, is one viability cell of
the paper's MBC on the compiled engine (5 s at 1 ms, ``viability``'s own path): the ratio says what
asking "could any controller?" costs against "does this one?".  Then a 2 x 13 strip of the grid
through the map's own runner on 1 and on 2 worker processes.  ``--full`` also times the default
13 x 33 grid as a user runs it (a fresh ``orthosis savable`` process, 2 workers): tens of minutes on
a shared 2-core machine.
"""

from __future__ import annotations

from orthosis_cli.parallel import single_threaded_blas

single_threaded_blas()

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from orthosis_cli import artefacts
from orthosis_cli.config import load
from orthosis_cli.control.controllers import load_controller
from orthosis_cli.model.io import load_model
from orthosis_cli.parallel import LocalExecutor, SerialExecutor
from orthosis_cli.savable import store
from orthosis_cli.savable.cells import OUTCOME_NAMES, solve_cell
from orthosis_cli.savable.config import SavableConfig
from orthosis_cli.savable.transcription import Transcription
from orthosis_cli.sim import viability as vb
from orthosis_cli.sim.viability import initial_states

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"
#: starts spread over the default grid: savable and infeasible ones, near upright and deep
SAMPLE = [(-25.0, 30.0), (-20.0, 0.0), (-15.0, 10.0), (-15.0, 40.0), (-10.0, 20.0), (-5.0, 50.0), (0.0, 0.0)]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true", help="also time the default 13 x 33 grid end to end")
    args = ap.parse_args()
    model = load_model(PAPER / "model.yaml")
    cfg = load(SavableConfig, PAPER / "savable.yaml")
    t0 = time.perf_counter()
    tr = Transcription(model, cfg)
    print(f"building the NLP: {time.perf_counter() - t0:.2f} s (once per worker process)")
    K = np.array([k for k, _ in SAMPLE])
    H = np.array([h for _, h in SAMPLE])
    X0 = initial_states(model, K, H)
    by: dict[str, list[float]] = {}
    for (k, h), x0 in zip(SAMPLE, X0, strict=True):
        t0 = time.perf_counter()
        code, _sol, _rep, iters, _ = solve_cell(tr, x0, None)
        dt = time.perf_counter() - t0
        by.setdefault(OUTCOME_NAMES[code], []).append(dt)
        print(f"  knee {k:6.1f} hip {h:5.1f}: {OUTCOME_NAMES[code]:<11} {iters:5d} iterations {dt:6.2f} s")
    all_t = [t for ts in by.values() for t in ts]
    vcfg = load(vb.ViabilityConfig, PAPER / "viability.yaml")
    vcfg = replace(vcfg, engine=replace(vcfg.engine, early_stop=False))
    ctl = load_controller(PAPER / "mbc.yaml", model)
    reps = []
    for _ in range(5):
        t0 = time.perf_counter()
        vb.compute_cells(model, ctl, vcfg, K, H)
        reps.append((time.perf_counter() - t0) / len(SAMPLE))
    base = statistics.median(reps)
    med = statistics.median(all_t)
    print(f"baseline, one viability cell (paper MBC, 5 s, no early stop): {1e3 * base:.2f} ms")
    for name, ts in by.items():
        print(f"savable, {name}: median {statistics.median(ts):.2f} s a start ({len(ts)} starts)")
    print(f"savable, every start: median {med:.2f} s = {med / base:.0f} x a viability cell")
    strip = replace(cfg, grid=replace(cfg.grid, hip_deg=(10.0, 20.0), hip_points=2))
    walls = {}
    with tempfile.TemporaryDirectory() as d:
        for n, ex in ((1, SerialExecutor()), (2, LocalExecutor(2))):
            prov = artefacts.Provenance(kind=artefacts.SAVABLE_KIND)
            t0 = time.perf_counter()
            with ex:
                store.run(model, strip, Path(d) / f"s{n}.h5", prov, executor=ex)
            walls[n] = time.perf_counter() - t0
            print(f"2 x 13 strip, {n} worker(s): {walls[n]:.1f} s, {walls[n] / 26:.2f} s a cell")
    print(f"1 -> 2 workers: {walls[1] / walls[2]:.2f} x")
    if args.full:
        with tempfile.TemporaryDirectory() as d:
            out = Path(d) / "savable.h5"
            cmd = [sys.executable, "-m", "orthosis_cli", "savable", "--model", str(PAPER / "model.yaml")]
            cmd += ["--config", str(PAPER / "savable.yaml"), "--out", str(out), "--workers", "2", "--json"]
            t0 = time.perf_counter()
            res = subprocess.run(cmd, capture_output=True, text=True, check=True)
            wall = time.perf_counter() - t0
            summary = json.loads(res.stdout)
            print(f"default 13 x 33 grid, 2 workers, whole process: {wall:.0f} s ({wall / 429:.2f} s a cell)")
            print("fractions: " + ", ".join(f"{k} {100 * v:.1f}%" for k, v in summary["fractions"].items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
