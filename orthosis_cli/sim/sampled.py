"""A sampled law in the loop (the MPC): the law asked once a period, the plant run with its torque held.

A law with a ``period_s`` (:class:`~orthosis_cli.control.mpc.MPCLaw`) is not a function of the state
that the compiled engine could evaluate at every RK4 stage: it solves an optimal-control problem from
the state at the start of each period.  :func:`run` alternates the two: the law's torques from the
state at :math:`t_k = k T`, then the compiled engine (:func:`orthosis_cli.sim.kernel.run_trajectory`,
the plant of every other path, pinned to ``Plant.accel``) for the period's RK4 steps with that torque
held (a tracking law with constant tables and no gain: exactly a held torque).
:func:`cells` judges a batch of starts this way, in the rows the engine's own cells have, so
``viability`` classifies them with the same :func:`~orthosis_cli.sim.verdict.judge`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.control.controllers import Controller
from orthosis_cli.control.tracking import TrackingLaw
from orthosis_cli.errors import ConfigError
from orthosis_cli.sim import kernel
from orthosis_cli.sim.metrics import MetricThresholds, compute

Array = NDArray[Any]

_NO_GAIN = np.zeros((2, 2, 6))


def is_sampled(controller: Any) -> bool:
    """Whether a law runs once a period (it has a ``period_s``) rather than at every step.

    Parameters
    ----------
    controller : Controller
        The law.
    """
    return getattr(controller, "period_s", None) is not None


def steps_per_period(controller: Controller, dt: float, key: str) -> int:
    """The RK4 steps of ``dt`` in one of the law's periods; a :class:`ConfigError` naming ``key`` if not whole.

    Parameters
    ----------
    controller : Controller
        A sampled law.
    dt : float
        The step, s.
    key : str
        The config key of the step, named in the error.
    """
    period = float(controller.period_s)  # type: ignore[attr-defined]
    k = period / dt
    if abs(k - round(k)) > 1e-9 or round(k) < 1:
        raise ConfigError(f"{key}: must divide the {controller.name} law's period {period:g} s, got {dt:g}")
    return round(k)


def held(u: Array, limit: float) -> Array:
    """The packed controller that holds torques ``u`` (2,): constant tables, no gain, saturated at ``limit``.

    Parameters
    ----------
    u : ndarray
        The knee and hip torques, Nm.
    limit : float
        The law's own torque limit, Nm: the tables' interpolation may round a torque at the limit an ulp past it.
    """
    uu = np.asarray(u, dtype=float)
    law = TrackingLaw.of([0.0, 1e9], np.zeros((2, 6)), np.stack([uu, uu]), _NO_GAIN, np.zeros((2, 6)), limit)
    return kernel.pack_controller(law)


def run(controller: Controller, p: Array, x0: Array, dt: float, n_steps: int, stop: Any = None) -> Array:
    """The record of :func:`~orthosis_cli.sim.kernel.run_trajectory` (every step) of a sampled law's run.

    Row k is the state at ``k dt`` and the torques held over the step that starts there.  The law is
    reset first (a new run) when it has a ``reset``.  ``stop(rows)``, called after each period with
    that period's rows, ends the run early when it returns True.

    Parameters
    ----------
    controller : Controller
        A sampled law.
    p : ndarray
        The packed plant.
    x0 : ndarray
        The initial state (6,).
    dt : float
        The RK4 step, s (it must divide the law's period).
    n_steps : int
        Steps to run.
    stop : callable, optional
        Ends the run when it returns True.
    """
    k_period = steps_per_period(controller, dt, "dt_s")
    reset = getattr(controller, "reset", None)
    if reset is not None:
        reset()
    limit = float(getattr(controller, "torque_limit_nm", math.inf))
    rows, x, k = [], np.asarray(x0, dtype=float)[:6].copy(), 0
    while True:
        u = np.asarray(controller.torques(x[:3], x[3:], None, k * dt), dtype=float)
        n = min(k_period, n_steps - k)
        rec = kernel.run_trajectory(x, p, held(u, limit), dt, n, 1)
        x, k = rec[-1, :6].copy(), k + n
        if k >= n_steps or (stop is not None and stop(rec)):
            rows.append(rec)  # the last state, with the torques of the period that ended there
            return np.concatenate(rows)
        rows.append(rec[:-1])


def cells(
    controller: Controller,
    p: Array,
    X0: Array,
    settings: Array,
    thresholds: MetricThresholds,
    support: tuple[float, float],
) -> Array:
    """The engine's result rows (:data:`~orthosis_cli.sim.kernel.CELL_FIELDS`) of a sampled law from starts ``X0``.

    Each step is judged as the engine judges it.  A run stops early where the engine's would: at its
    first failure with the settings' ``stop_at_failure``, or destabilised with ``early_stop`` (the
    engine's stop at rest is not taken: a re-planning law at rest is not shown to stay there).

    Parameters
    ----------
    controller : Controller
        A sampled law.
    p : ndarray
        The packed plant.
    X0 : ndarray
        The starts (n, 6), each with a balanced ankle.
    settings : ndarray
        The engine's settings (:func:`orthosis_cli.sim.kernel.settings`): the step, the horizon, the stops.
    thresholds : MetricThresholds
        The settling band, the hyperextension and destabilisation thresholds.
    support : tuple of float
        The heel and toe of the support region, m.
    """
    L = kernel.LAYOUT
    dt, n_steps = float(settings[L["S_DT"]]), int(settings[L["S_STEPS"]])
    early, at_failure = bool(settings[L["S_EARLY"]]), bool(settings[L["S_STOP_AT_FAILURE"]])
    for key, option in (("S_ZMP_MIN_FZ", "judging.zmp_min_vertical_force_n"), ("S_FAIL_TORQUE", "a torque failure")):
        if math.isfinite(float(settings[L[key]])):
            raise ConfigError(f"{option}: not supported for a sampled law ({controller.name})")
    heel, toe = support
    band, hyper = math.radians(thresholds.settle_band_deg), math.radians(thresholds.hyperextension_deg)
    destab = math.radians(thresholds.destabilised_deg)
    up = np.array([math.pi / 2, 0.0, 0.0])

    def failing(rec: Array) -> Array:
        dev = np.abs(rec[:, :3] - up).max(axis=-1)
        inside = (rec[:, 15] >= heel) & (rec[:, 15] <= toe)
        return (rec[:, 1] >= hyper) | ~inside | (dev > destab)

    def stop(rec: Array) -> bool:
        dev = np.abs(rec[:, :3] - up).max(axis=-1)
        return bool((at_failure and failing(rec).any()) or (early and (dev > destab).any()))

    # a chunk may run beside others in threads: its own law, whose solver memory and guesses no other touches
    fresh = getattr(controller, "fresh", None)
    law = fresh() if fresh is not None else controller
    out = []
    for x0 in X0:
        rec = run(law, p, x0, dt, n_steps, stop)
        if rec.shape[0] <= n_steps:  # stopped: the record up to (and including) the step that stopped it
            fail = failing(rec) if at_failure else np.abs(rec[:, :3] - up).max(axis=-1) > destab
            rec = rec[: int(np.argmax(fail)) + 1]
        t = np.arange(rec.shape[0]) * dt
        q, qd, u, zmp = rec[:, :3], rec[:, 3:6], rec[:, 10:12], rec[:, 15]
        m = compute(t, q, u, zmp, support, thresholds)
        dev = np.abs(q - up).max(axis=-1)
        inside = (zmp >= heel) & (zmp <= toe)
        outside = np.nonzero(dev > band)[0]
        failed = np.nonzero(failing(rec))[0]
        stopped = rec.shape[0] - 1 if rec.shape[0] <= n_steps else n_steps
        out.append([
            m["peak_torque_knee_nm"], m["peak_torque_hip_nm"], q[:, 1].max(), dev.max(), m["zmp_min_m"],
            m["zmp_max_m"], float(np.count_nonzero(~inside)), float(outside[-1]) if outside.size else -1.0,
            float(len(t)), float(stopped), float(failed[0]) if failed.size else -1.0, float(dev[-1]),
            float(np.abs(qd[-1]).max()),
        ])  # fmt: skip
    return np.array(out, dtype=float).reshape(-1, kernel.N_FIELDS)
