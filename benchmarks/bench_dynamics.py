"""Vectorised plant dynamics vs a per-state Python loop, measured in the same run.

Prints the cost per state of ``Plant.accel`` on a batch of N states and on the
same states one at a time, and their ratio (medians of repeats).
"""

from __future__ import annotations

from orthosis_cli.parallel import single_threaded_blas

single_threaded_blas()  # as the CLI does, before numpy loads

import statistics
import time
from pathlib import Path

import numpy as np

from orthosis_cli.api import load_model
from orthosis_cli.model import Q0
from orthosis_cli.model.plant import Plant

ROOT = Path(__file__).resolve().parent.parent


def _median_time(fn: object, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()  # type: ignore[operator]
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    plant = Plant(load_model(ROOT / "configs" / "paper" / "model.yaml"))
    rng = np.random.default_rng(0)
    n = 4096
    q = Q0 + rng.uniform(-0.5, 0.5, size=(n, 3))
    qd = rng.normal(size=(n, 3))
    u = rng.normal(size=(n, 2))
    batch = _median_time(lambda: plant.accel(q, qd, u), 15) / n
    m = 256
    loop = _median_time(lambda: [plant.accel(q[i], qd[i], u[i]) for i in range(m)], 5) / m
    print(f"Plant.accel batch of {n}: {batch * 1e6:.2f} us/state")
    print(f"Plant.accel one state at a time: {loop * 1e6:.2f} us/state")
    print(f"ratio (loop / batch): {loop / batch:.1f}x")


if __name__ == "__main__":
    main()
