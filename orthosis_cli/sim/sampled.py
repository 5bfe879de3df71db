"""A sampled law in the loop (the MPC): the law asked once a period, the plant run with its torque held.

A law with a ``period_s`` (:class:`~orthosis_cli.control.mpc.MPCLaw`) is not a function of the state
that the compiled engine could evaluate at every RK4 stage: it solves an optimal-control problem from
the state at the start of each period.  :func:`run` alternates the two: the law's torques from the
state at :math:`t_k = k T`, then the compiled engine (:func:`orthosis_cli.sim.kernel.run_trajectory`,
the plant of every other path, pinned to ``Plant.accel``) for the period's RK4 steps with that torque
held (a tracking law with constant tables and no gain: exactly a held torque).
:func:`cells` judges a batch of starts this way, in the rows the engine's own cells have, so
``viability`` and ``robustness`` judge them with the same :func:`~orthosis_cli.sim.verdict.judge`, and
under the same perturbations (the delay and the measurement noise here, the rest inside the engine).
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

Array = NDArray[Any]

_NO_GAIN = np.zeros((2, 2, 6))
#: rows per batch task of a sampled law (a run is about a second of solves, a compiled law's a millisecond)
ROWS_PER_TASK = 8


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


def run(
    controller: Controller,
    p: Array,
    x0: Array,
    dt: float,
    n_steps: int,
    stop: Any = None,
    r: Array | None = None,
) -> Array:
    """The record of :func:`~orthosis_cli.sim.kernel.run_trajectory` (every step) of a sampled law's run.

    Row k is the state at ``k dt`` and the torques held over the step that starts there.  The law is
    reset first (a new run) when it has a ``reset``.  ``stop(rows)``, called after each period with
    that period's rows, ends the run early when it returns True.

    Under a perturbation ``r`` the law sees what a compiled law would: the state ``delay`` steps ago
    plus the kernel's own measurement noise of that step (:func:`~orthosis_cli.sim.kernel.noise`).
    The torque noise, the actuators' lag and the pushes act inside the engine, each period continuing
    the run's noise counter, push clock and lagged torques (:func:`~orthosis_cli.sim.kernel.continued`).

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
    r : ndarray, optional
        A :func:`~orthosis_cli.sim.kernel.perturbation` (default: none).
    """
    L = kernel.LAYOUT
    k_period = steps_per_period(controller, dt, "dt_s")
    reset = getattr(controller, "reset", None)
    if reset is not None:
        reset()
    limit = float(getattr(controller, "torque_limit_nm", math.inf))
    rr = kernel.NO_PERTURBATION if r is None else np.asarray(r, dtype=float)
    delay, lag = int(rr[L["R_DELAY"]]), float(rr[L["R_LAG"]])
    noisy = rr[L["R_NOISE_Q"]] > 0.0 or rr[L["R_NOISE_QD"]] > 0.0
    states = np.empty((n_steps + 1, 6))  # by step: what a delayed view reads
    states[0] = np.asarray(x0, dtype=float)[:6]
    rows, ua, k = [], np.zeros(2), 0
    while True:
        seen = states[max(k - delay, 0)].copy()  # before t = 0 the system rested at its start, as in the kernel
        if noisy:
            seen += kernel.noise(rr, k)[:6]
        u = np.asarray(controller.torques(seen[:3], seen[3:], None, k * dt), dtype=float)
        n = min(k_period, n_steps - k)
        rec = kernel.run_trajectory(states[k], p, held(u, limit), dt, n, 1, kernel.continued(rr, k, ua))
        states[k : k + n + 1] = rec[:, :6]
        if lag < 1.0:  # the engine's update, once a step, towards the held command
            cmd = np.clip(u, -limit, limit)
            for _ in range(n):
                ua = ua + lag * (cmd - ua)
        k += n
        if k >= n_steps or (stop is not None and stop(rec)):
            rows.append(rec)  # the last state, with the torques of the period that ended there
            return np.concatenate(rows)
        rows.append(rec[:-1])


def cells(
    controller: Controller,
    P: Array,
    X0: Array,
    settings: Array,
    R: Array | None = None,
    pi: Array | None = None,
    ri: Array | None = None,
) -> Array:
    """The engine's result rows (:data:`~orthosis_cli.sim.kernel.CELL_FIELDS`) of a sampled law from starts ``X0``.

    Row ``i`` runs on the packed plant ``P[pi[i]]`` under the perturbation ``R[ri[i]]`` (defaults:
    the first plant, no perturbation), as :func:`~orthosis_cli.sim.kernel.run_cells` does.  Each step
    is judged as the engine judges it, with the settings' band, hyperextension and destabilisation
    thresholds and the plant's support region.  A run stops early where the engine's would: at its
    first failure with the settings' ``stop_at_failure``, or destabilised with ``early_stop`` (the
    engine's stop at rest is not taken: a re-planning law at rest is not shown to stay there).

    Parameters
    ----------
    controller : Controller
        A sampled law.
    P : ndarray
        Packed plants (n_p, N_PLANT), or one (N_PLANT,).
    X0 : ndarray
        The starts (n, 6), each with a balanced ankle.
    settings : ndarray
        The engine's settings (:func:`orthosis_cli.sim.kernel.settings`): the step, the horizon, the
        thresholds, the stops.
    R : ndarray, optional
        Perturbations (n_r, N_PERT).
    pi, ri : ndarray, optional
        Each row's plant and perturbation.
    """
    L = kernel.LAYOUT
    dt, n_steps = float(settings[L["S_DT"]]), int(settings[L["S_STEPS"]])
    early, at_failure = bool(settings[L["S_EARLY"]]), bool(settings[L["S_STOP_AT_FAILURE"]])
    for key, option in (("S_ZMP_MIN_FZ", "judging.zmp_min_vertical_force_n"), ("S_FAIL_TORQUE", "a torque failure")):
        if math.isfinite(float(settings[L[key]])):
            raise ConfigError(f"{option}: not supported for a sampled law ({controller.name})")
    band, hyper, destab = (float(settings[L[k]]) for k in ("S_BAND", "S_HYPER", "S_DESTAB"))
    Pa = np.asarray(P, dtype=float).reshape(-1, kernel.N_PLANT)
    n_rows = np.asarray(X0).shape[0]
    pia = np.zeros(n_rows, dtype=np.int64) if pi is None else np.asarray(pi, dtype=np.int64)
    Ra = None if R is None else np.asarray(R, dtype=float).reshape(-1, kernel.N_PERT)
    ria = np.zeros(n_rows, dtype=np.int64) if ri is None else np.asarray(ri, dtype=np.int64)
    up = np.array([math.pi / 2, 0.0, 0.0])

    # a chunk may run beside others in threads: its own law, whose solver memory and guesses no other touches
    fresh = getattr(controller, "fresh", None)
    law = fresh() if fresh is not None else controller
    out = []
    for i, x0 in enumerate(X0):
        p = Pa[pia[i]]
        heel, toe = float(p[L["P_HEEL"]]), float(p[L["P_TOE"]])

        def failing(rec: Array, heel: float = heel, toe: float = toe) -> Array:
            dev = np.abs(rec[:, :3] - up).max(axis=-1)
            inside = (rec[:, 15] >= heel) & (rec[:, 15] <= toe)
            return np.asarray((rec[:, 1] >= hyper) | ~inside | (dev > destab))

        def stop(rec: Array, failing: Any = failing) -> bool:
            dev = np.abs(rec[:, :3] - up).max(axis=-1)
            return bool((at_failure and failing(rec).any()) or (early and (dev > destab).any()))

        rec = run(law, p, x0, dt, n_steps, stop, None if Ra is None else Ra[ria[i]])
        if rec.shape[0] <= n_steps:  # stopped: the record up to (and including) the step that stopped it
            fail = failing(rec) if at_failure else np.abs(rec[:, :3] - up).max(axis=-1) > destab
            rec = rec[: int(np.argmax(fail)) + 1]
        q, qd, u, zmp = rec[:, :3], rec[:, 3:6], np.abs(rec[:, 10:12]), rec[:, 15]
        dev = np.abs(q - up).max(axis=-1)
        inside = (zmp >= heel) & (zmp <= toe)
        outside = np.nonzero(dev > band)[0]
        failed = np.nonzero(failing(rec))[0]
        stopped = rec.shape[0] - 1 if rec.shape[0] <= n_steps else n_steps
        out.append([
            u[:, 0].max(), u[:, 1].max(), q[:, 1].max(), dev.max(), zmp.min(),
            zmp.max(), float(np.count_nonzero(~inside)), float(outside[-1]) if outside.size else -1.0,
            float(rec.shape[0]), float(stopped), float(failed[0]) if failed.size else -1.0, float(dev[-1]),
            float(np.abs(qd[-1]).max()), float(np.abs(qd[:, 1:]).max()),
        ])  # fmt: skip
    return np.array(out, dtype=float).reshape(-1, kernel.N_FIELDS)
