"""Helpers for the rig tests (not a test module)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from orthosis_cli.model import Q0, Model
from orthosis_cli.rig.config import HostConfig, RigConfig, SafetyLimits, Truth


def ideal_config(duration_s: float = 2.0, **kw: Any) -> RigConfig:
    """Lock-step, no chatter guard, limits out of the way: the plant as simulate sees it."""
    base = RigConfig()
    ex = replace(base.experiments, crouch_to_stand=replace(base.experiments.crouch_to_stand, duration_s=duration_s))
    cfg = replace(
        base,
        safety=SafetyLimits(torque_limit_nm=40.0, thermal=False, torque_fault_nm=60.0),
        host=HostConfig(chatter_guard=False),
        experiments=ex,
    )
    return replace(cfg, **kw)


IDEAL = Truth(ideal=True)


def short(cfg: RigConfig, duration_s: float) -> RigConfig:
    ex = replace(cfg.experiments, crouch_to_stand=replace(cfg.experiments.crouch_to_stand, duration_s=duration_s))
    return replace(cfg, experiments=ex)


def reference(model: Model, controller: Any, q0: np.ndarray, t: np.ndarray) -> np.ndarray:
    """What ``orthosis simulate`` computes for the same start (default plant and integrator), sampled at t."""
    from orthosis_cli.sim.simulate import InitialCondition, SimulateConfig, simulate

    rel = np.degrees(q0 - Q0)
    duration = math.ceil(float(t[-1]) * 1000.0) / 1000.0
    cfg = SimulateConfig(
        initial=InitialCondition(knee_deg=float(rel[1]), hip_deg=float(rel[2]), ankle_deg=float(rel[0])),
        duration_s=duration,
    )
    traj = simulate(model, controller, cfg)
    return np.stack([np.interp(t, traj.t, traj.q[:, j]) for j in range(3)], axis=-1)


def crouched(cfg: RigConfig) -> np.ndarray:
    d = cfg.experiments.crouch_to_stand.initial_deg
    return np.array([math.pi / 2 + math.radians(d[0]), math.radians(d[1]), math.radians(d[2])])


def truth_after_enable(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t from the enable tick, truth q (T, 2, 3), truth applied torque (T, 2, 2))."""
    import h5py

    with h5py.File(path, "r") as fh:
        e = int(fh.attrs["enable_tick"])
        dt = float(fh.attrs["period_s"])
        tick = fh["truth/tick"][()]
        sel = tick >= e
        return (tick[sel] - e) * dt, fh["truth/q"][()][sel], fh["truth/u_applied"][()][sel]
