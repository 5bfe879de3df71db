"""Cost of one rig control period, measured in the same run (medians of repeats).

Prints: the plant's RK4 step per period on the numpy path (baseline) and on the compiled
path the standing device uses, with their ratio; a full lock-step period over the virtual
bus (host + device + protocol + recording) against the control period; and the
deadline-miss rate of the real-time mode at the default rate, in-process.
"""

from __future__ import annotations

from orthosis_cli.parallel import single_threaded_blas

single_threaded_blas()  # as the CLI does, before numpy loads

import statistics
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from orthosis_cli.api import load_model
from orthosis_cli.control.controllers import load_controller
from orthosis_cli.rig.config import RigConfig, Truth
from orthosis_cli.rig.fixtures import Legs, leg_params
from orthosis_cli.rig.run import RigRunSpec, run_rig

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    model = load_model(ROOT / "configs" / "paper" / "model.yaml")
    ctrl = load_controller(ROOT / "configs" / "paper" / "mbc.yaml", model)
    cfg = RigConfig()
    truth = Truth()
    q = np.tile([1.64, -0.41, 0.94], (2, 1))
    qd = np.zeros((2, 3))
    u = np.ones((2, 2))

    def step_cost(legs: Legs) -> float:
        legs.rk4(q, qd, u, cfg.period_s / cfg.substeps)  # compile / warm up
        samples = []
        for _ in range(7):
            t0 = time.perf_counter()
            for _ in range(200):
                legs.rk4(q, qd, u, cfg.period_s / cfg.substeps)
            samples.append((time.perf_counter() - t0) / 200 * cfg.substeps)
        return statistics.median(samples)

    params = leg_params(truth, model.params)
    base = step_cost(Legs(*params, "standing", truth, compiled=False))
    fast = step_cost(Legs(*params, "standing", truth))
    runs = []
    with tempfile.TemporaryDirectory() as d:
        for i in range(3):
            c = replace(
                cfg,
                experiments=replace(
                    cfg.experiments, crouch_to_stand=replace(cfg.experiments.crouch_to_stand, duration_s=1.0)
                ),
            )
            t0 = time.perf_counter()
            s = run_rig(model, ctrl, RigRunSpec("crouch-to-stand"), c, truth, Path(d) / f"r{i}.h5")
            runs.append((time.perf_counter() - t0) / s["device"]["ticks"])
        rt = replace(c, timing="realtime")
        s = run_rig(model, ctrl, RigRunSpec("crouch-to-stand"), rt, truth, Path(d) / "rt.h5")
    period = statistics.median(runs)
    print(f"plant RK4 per period, numpy (baseline): {base * 1e3:.3f} ms")
    print(f"plant RK4 per period, compiled:         {fast * 1e3:.4f} ms  ({base / fast:.0f}x faster)")
    print(f"lock-step period over the virtual bus:  {period * 1e3:.3f} ms  ({period / base:.2f}x the numpy step)")
    print(f"lock-step speed vs real time at {cfg.control_rate_hz:g} Hz: {cfg.period_s / period:.2f}x")
    dev = s["device"]
    print(
        f"real-time {cfg.control_rate_hz:g} Hz in-process: {dev['deadline_misses']} of "
        f"{dev['ticks'] + dev['deadline_misses']} activations missed ({100 * dev['deadline_miss_rate']:.1f}%)"
    )


if __name__ == "__main__":
    main()
