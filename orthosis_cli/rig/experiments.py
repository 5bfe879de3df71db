r"""The rig's experiments, each a host-side script over the bus.

* ``crouch-to-stand`` (Sect. 5): the standing fixture, crouched at rest
  (``initial_deg`` from upright, Sect. 4.1's balanced pose); the controller
  runs on the host's estimates for ``duration_s``.
* ``ankle-load`` (Sect. 2.3): the foot-shank fixture; the bench applies known
  ankle moments, ramped to each of ``steps`` levels up to ``max_moment_nm`` in
  the dorsiflexion and then the plantarflexion direction; the settled IMU angle
  (mean of the last ``average_s`` of each hold) is recorded with each load as the
  bench's load cell reads it (:class:`~orthosis_cli.rig.sensors.Instruments`).
* ``shank-release`` (Sect. 2.4): the same fixture; a cable load of
  ``moment_nm`` sets an initial angle in each direction and is cut; the free
  response is recorded (``pre_release_s`` before the cut, ``record_s`` after);
  the experimenter's hand pushes briefly after the cut (``disturbance_nm``).
* ``thigh-torso-excitation`` (Sect. 2.5): the upside-down fixture, shank
  grounded; open-loop torques :math:`u_2 = A_k\sin(2\pi n_k t/T)`,
  :math:`u_3 = -A_h\sin(2\pi n_h t/T)` (11 and 10 cycles in T = 30 s, 6.0 and
  2.5 Nm, out of phase at the start, in phase mid-period), four periods; the
  recorded torque is the measured one (command + the instruments' noise).

The IMU angle of the foot-shank experiments is expressed in the foot frame of
Eq. 8: :math:`\theta = (\hat q_1 - \pi/2) + \theta^*`, with :math:`\theta^*` the
zero-moment angle of the host's model (the unloaded foot rests near it).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.control.controllers import Controller, SampledLaw, for_start
from orthosis_cli.errors import RigError, SynthesisError
from orthosis_cli.model import Model
from orthosis_cli.rig.fixtures import FixtureName
from orthosis_cli.rig.host import Estimate, Host, Observation
from orthosis_cli.rig.protocol import Command, State
from orthosis_cli.rig.sensors import Instruments

Array = NDArray[Any]

ExperimentName = Literal["crouch-to-stand", "ankle-load", "shank-release", "thigh-torso-excitation"]
EXPERIMENTS: tuple[ExperimentName, ...] = ("crouch-to-stand", "ankle-load", "shank-release", "thigh-torso-excitation")
FIXTURE_OF: dict[str, FixtureName] = {
    "crouch-to-stand": "standing",
    "ankle-load": "foot-shank",
    "shank-release": "foot-shank",
    "thigh-torso-excitation": "upside-down",
}
#: periods recorded after the device left ``enabled`` (to show the torque at zero)
TAIL_PERIODS = 10
#: how long the host waits for the device to report ``enabled`` after ENABLE
ENABLE_TIMEOUT_S = 0.5
#: periods between two RESETs (or re-ENABLEs) of a recovery while the device's state does not change
RETRY_PERIODS = 20


@dataclass
class HostLog:
    """Per-period host rows (also streamed by the recorder when one is attached)."""

    rows: list[dict[str, Any]] = field(default_factory=list)

    def array(self, key: str) -> Array:
        """One column of the rows, stacked along a first (period) axis; empty when there are no rows.

        Parameters
        ----------
        key : str
            A row's key (``t_s``, ``tick``, ``q``, ``qd``, ``u_cmd``, ``guard``, ...).
        """
        return np.stack([np.asarray(r[key]) for r in self.rows]) if self.rows else np.zeros((0,))


def _row(host: Host, t: float, obs: Observation, est: Estimate, u: Array, guard: Array, bench: float) -> dict[str, Any]:
    return {
        "t_s": t,
        "tick": obs.tick,
        "q": est.q,
        "qd": est.qd,
        "u_cmd": u,
        "guard": guard,
        "imu": obs.imu,
        "bench_moment_nm": bench,
        "state": int(obs.state),
        "fault_flags": obs.fault_flags,
        "complete": obs.complete,
    }


#: plans the start (6,) it is given: its tracking law and a description (``plan.online``), or raises
#: :class:`~orthosis_cli.errors.SynthesisError`
Planner = Callable[[Array], tuple[Controller, str]]


def _pick(host: Host, library: Any, est: Estimate, planner: Planner | None = None) -> Controller:
    """A plan library's plan for the measured start (both legs' mean: the fixture couples them), as an event.

    With a ``planner`` (``library.plan_on_rig``) a start further than its ``beyond_deg`` from every plan's
    start is planned instead; while it plans, the device stays ready.
    """
    tick = time.perf_counter()
    start = np.concatenate([est.q.mean(axis=0), np.zeros(3)])
    rig_plan = getattr(library, "plan_on_rig", None)
    dist = float(np.asarray(library.distance_deg(start)).reshape(-1)[0])
    if planner is not None and rig_plan is not None and dist > rig_plan.beyond_deg:
        knee, hip = math.degrees(start[1]), math.degrees(start[2])
        host.event(
            "plan",
            "planning",
            f"the nearest plan's start is {dist:.2f} deg from the measured start (knee {knee:.2f}, hip {hip:.2f} "
            f"deg), beyond {rig_plan.beyond_deg:g} deg: planning it, at most {rig_plan.time_limit_s:g} s",
        )
        try:
            law, how = planner(start)
        except SynthesisError as exc:
            host.event("plan", "no-plan", str(exc))
            raise SynthesisError(f"{exc}; the device was not enabled") from None
        host.event("plan", "planned", f"{how}, in {time.perf_counter() - tick:.1f} s; the device was ready meanwhile")
        return law
    law = for_start(library, start)
    how = library.describe(start)
    host.event(
        "plan",
        "picked",
        f"{how} (measured knee {math.degrees(start[1]):.2f}, hip {math.degrees(start[2]):.2f} deg), in "
        f"{1e3 * (time.perf_counter() - tick):.2f} ms",
    )
    return law


def crouch_to_stand(
    host: Host, controller: Controller, duration_s: float, sink: Any = None, planner: Planner | None = None
) -> HostLog:
    """Enable, run the controller on the host's estimates, disable.

    The rig config's fault injection (torque offset, commands that stop, an e-stop)
    acts here.  Without ``faults.recover_after_s`` the run ends after ``duration_s`` or
    :data:`TAIL_PERIODS` periods after the device left ``enabled``.  With it, a device in
    ``fault`` or ``safe-off`` is sent RESET ``recover_after_s`` after it left ``enabled``
    (again every :data:`RETRY_PERIODS` while nothing changes) and, once ``ready``, ENABLE
    with the controller's next command; the run goes on to ``duration_s`` and records
    every period on the way (zero command while the device is not enabled).  The host's
    complementary filter runs through it all, so the IMU is not calibrated again (the
    dummy is not at rest then).  A device that does not report ``enabled`` within
    :data:`ENABLE_TIMEOUT_S` of the first ENABLE raises :class:`~orthosis_cli.errors.RigError`.

    Parameters
    ----------
    host : Host
        The host, on the bus to a device in the standing fixture.
    controller : Controller
        Computes the (2, 2) torques from the host's estimates.
    duration_s : float
        How long to run, s from the first command.
    sink : callable, optional
        Receives each period's host row as it is taken (the recorder).
    planner : callable, optional
        Plans a start a plan library has no plan near (``library.plan_on_rig``), before the first ENABLE.
    """
    log = HostLog()
    fi = host.cfg.faults
    obs = host.bring_up()
    est: Estimate | None = None
    picks = hasattr(controller, "for_start")
    if picks and planner is not None and getattr(controller, "plan_on_rig", None) is not None:
        # a plan can take seconds: made before the run's clock starts, then a fresh period to start from
        est = host.estimate(obs, est)
        controller = _pick(host, controller, est, planner)
        picks = False
        obs = host.wait()
    t0 = host.t
    stopped = False
    estopped = False
    tail = 0
    first = True
    seen_enabled = False
    law = SampledLaw(controller, (2,))
    prev: tuple[Array, Array, Array] | None = None
    t_prev = 0.0
    t_down: float | None = None  # when the device left enabled (recovery)
    last_reset = -RETRY_PERIODS  # period of the last RESET
    reenabling = False  # ENABLE sent after a RESET, the device not yet seen enabled
    t_reenable = 0.0
    t_law = 0.0  # when the law started (the first ENABLE, or a recovery's): a time-varying law's time 0
    period = 0
    while True:
        t = host.t - t0
        est = host.estimate(obs, est)
        if first and picks:  # the device is still ready: the plan comes from the measured start
            controller = _pick(host, controller, est)
            law = SampledLaw(controller, (2,))
        u = np.zeros((2, 2))
        guard = np.zeros((2, 2), dtype=bool)
        seen_enabled = seen_enabled or obs.state == State.ENABLED
        if obs.state != State.READY or t - t_reenable > ENABLE_TIMEOUT_S:
            reenabling = False  # enabled (or faulted) again; or no answer, and ENABLE goes again below
        # in real time the first periods after ENABLE (the first, or a recovery's) may still report ready
        enabled = first or obs.state == State.ENABLED or (obs.state == State.READY and (reenabling or not seen_enabled))
        if not first and not seen_enabled and t > ENABLE_TIMEOUT_S:
            raise RigError(f"device did not enable within {ENABLE_TIMEOUT_S:g} s (state {obs.state.name.lower()})")
        reenable = False
        if not enabled and fi.recover_after_s is not None:
            if t_down is None:
                t_down = t
            if obs.state in (State.FAULT, State.SAFE_OFF):
                if t - t_down >= fi.recover_after_s - 1e-9 and period - last_reset >= RETRY_PERIODS:
                    host.send_control(Command.RESET)
                    last_reset = period
            elif obs.state == State.READY and not reenabling:
                # RESET done: enable again with this period's command; the law starts afresh, as at the start
                reenable = reenabling = enabled = True
                t_reenable = t_law = t
                law, prev = SampledLaw(controller, (2,)), None
        if obs.state == State.ENABLED:
            t_down = None
        if enabled:
            # forward Euler at the host's rate from the last period's estimate and command, over the time
            # actually elapsed (a real-time host may skip periods)
            if prev is not None:
                law.advance(*prev, t - t_prev)
            # a tracked plan's time is the time since the law started, as a simulation's is since its start
            u_cmd = np.asarray(law.torques(est.q, est.qd, t=t - t_law), dtype=float)
            prev, t_prev = (est.q.copy(), est.qd.copy(), u_cmd), t
            u, guard = host.chatter_guard(u_cmd, est)
            if fi.estop_at_s is not None and t >= fi.estop_at_s and not estopped:
                host.send_control(Command.ESTOP)
                estopped = True
            if fi.stop_commands_after_s is not None and t >= fi.stop_commands_after_s:
                if not stopped:
                    host.event("inject", "commands-stopped")
                    stopped = True
            else:
                u = u + fi.torque_offset_nm
                if first or reenable:
                    host.send_control(Command.ENABLE)
                host.send_torques(u)
        first = False
        row = _row(host, t, obs, est, u if enabled and not stopped else np.zeros((2, 2)), guard, 0.0)
        log.rows.append(row)
        if sink is not None:
            sink(row)
        if not enabled and fi.recover_after_s is None:
            tail += 1
            if tail > TAIL_PERIODS:
                break
        if t >= duration_s - 1e-9:
            break
        obs = host.wait()
        period += 1
    if host.state == State.ENABLED:
        host.send_control(Command.DISABLE)
        host.wait()
    return log


def ankle_load(
    host: Host, model: Model, cfg: Any, sink: Any = None, instruments: Instruments | None = None
) -> dict[str, Array]:
    r"""Known moments in both directions; settled IMU angle (foot frame) at each.

    Parameters
    ----------
    host : Host
        The host, on the bus to a device in the foot-shank fixture.
    model : Model
        The host's model; its :math:`\theta^*` places the foot frame.
    cfg : AnkleLoadConfig
        The levels, ramp, hold and averaging times.
    sink : callable, optional
        Receives each period's host row.
    instruments : Instruments, optional
        The load cell that records each moment; the applied moment is recorded when None.

    Returns
    -------
    dict of array
        ``moment_nm``, ``angle_rad`` (rad, foot frame) and ``direction`` (+1, -1; +1 for the start) per load point:
        the unloaded start, then ``steps`` levels in each direction.
    """
    host.bring_up()
    dt = host.dt
    theta_star = model.ankle.theta_star
    n_ramp = max(round(cfg.ramp_s / dt), 1)
    n_hold = max(round(cfg.hold_s / dt), 1)
    n_avg = max(round(cfg.average_s / dt), 1)
    moments, angles, dirs = [], [], []
    est: Estimate | None = None
    current = 0.0
    levels = [cfg.max_moment_nm * (i + 1) / cfg.steps for i in range(cfg.steps)]

    def run_to(target: float) -> float:
        nonlocal current, est
        start = current
        samples = []
        for k in range(n_ramp + n_hold):
            m = start + (target - start) * min((k + 1) / n_ramp, 1.0)
            host.send_bench(m)
            obs = host.wait()
            est = host.estimate(obs, est)
            if sink is not None:
                sink(_row(host, host.t, obs, est, np.zeros((2, 2)), np.zeros((2, 2), bool), m))
            if k >= n_ramp + n_hold - n_avg:
                samples.append(est.q[0, 0])
        current = target
        return float(np.mean(samples))

    def read(m: float) -> float:
        return m if instruments is None else instruments.moment(m)

    moments.append(read(0.0))
    angles.append(run_to(0.0) - math.pi / 2 + theta_star)
    dirs.append(1)
    for direction in (1, -1):
        for m in levels:
            q1 = run_to(direction * m)
            moments.append(read(direction * m))
            angles.append(q1 - math.pi / 2 + theta_star)
            dirs.append(direction)
        run_to(0.0)
    return {
        "moment_nm": np.asarray(moments),
        "angle_rad": np.asarray(angles),
        "direction": np.asarray(dirs, dtype=np.int8),
    }


def shank_release(host: Host, model: Model, cfg: Any, sink: Any = None) -> list[dict[str, Any]]:
    r"""A cable load in each direction, then the cut; the free response in the foot frame.

    Parameters
    ----------
    host : Host
        The host, on the bus to a device in the foot-shank fixture.
    model : Model
        The host's model; its :math:`\theta^*` places the foot frame.
    cfg : ShankReleaseConfig
        The cable moment, ramp and hold, the recording window and the hand's push.
    sink : callable, optional
        Receives each period's host row.

    Returns
    -------
    list of dict
        One trial per direction (+1, then -1): ``t_s`` (s from the start of the record,
        ``pre_release_s`` before the cut), ``angle_rad``, ``release_time_s`` and ``direction``.
    """
    host.bring_up()
    dt = host.dt
    theta_star = model.ankle.theta_star
    n_ramp = max(round(cfg.ramp_s / dt), 1)
    n_hold = max(round(cfg.hold_s / dt), 1)
    n_pre = round(cfg.pre_release_s / dt)
    n_rec = max(round(cfg.record_s / dt), 1)
    est: Estimate | None = None
    trials = []
    for direction in (1, -1):
        target = direction * cfg.moment_nm
        t_rec: list[float] = []
        a_rec: list[float] = []
        for k in range(n_ramp + n_hold + n_rec):
            if k < n_ramp:
                m = target * (k + 1) / n_ramp
            elif k < n_ramp + n_hold:
                m = target
            else:
                # the cable is cut; the hand follows the shank for a moment
                tc = (k - n_ramp - n_hold) * dt
                m = 0.0
                if tc < cfg.disturbance_s:
                    m = -direction * cfg.disturbance_nm * math.sin(math.pi * tc / cfg.disturbance_s)
            host.send_bench(m)
            obs = host.wait()
            est = host.estimate(obs, est)
            if sink is not None:
                sink(_row(host, host.t, obs, est, np.zeros((2, 2)), np.zeros((2, 2), bool), m))
            # the observation after sending load m at step k shows the state one period later
            if k + 1 >= n_ramp + n_hold - n_pre:
                t_rec.append(len(t_rec) * dt)
                a_rec.append(est.q[0, 0] - math.pi / 2 + theta_star)
        trials.append(
            {
                "t_s": np.asarray(t_rec),
                "angle_rad": np.asarray(a_rec),
                "release_time_s": n_pre * dt,
                "direction": direction,
            }
        )
    return trials


def excitation(t: Array | float, cfg: Any) -> Array:
    """The excitation torques [knee, hip] of Sect. 2.5 at time(s) t, shape (..., 2) Nm.

    Parameters
    ----------
    t : float or array
        Time from the start of the excitation, s.
    cfg : ThighTorsoConfig
        Amplitudes, cycle counts and period.
    """
    tt = np.asarray(t, dtype=float)
    uk = cfg.knee_amplitude_nm * np.sin(2 * math.pi * cfg.knee_cycles * tt / cfg.period_s)
    uh = -cfg.hip_amplitude_nm * np.sin(2 * math.pi * cfg.hip_cycles * tt / cfg.period_s)
    return np.stack([uk, uh], axis=-1)


def thigh_torso_excitation(
    host: Host, shank_angle: float, cfg: Any, sink: Any = None, instruments: Instruments | None = None
) -> dict[str, Array]:
    """Open-loop excitation of the upside-down double pendulum; angles in Eq. 10's frame.

    The run stops early (an ``abort`` event) when the device leaves ``enabled``.

    Parameters
    ----------
    host : Host
        The host, on the bus to a device in the upside-down fixture.
    shank_angle : float
        The fixture's held shank angle, rad; plus the knee angle it gives the thigh angle of Eq. 10.
    cfg : ThighTorsoConfig
        Amplitudes, cycle counts, period and number of periods.
    sink : callable, optional
        Receives each period's host row.
    instruments : Instruments, optional
        The torque measurement recorded with the data; the commanded torque is recorded when None.

    Returns
    -------
    dict of array
        ``t_s`` (s), ``q_rad`` (n, 2) [thigh, hip] of the left leg and ``u_nm`` (n, 2) [knee, hip].
    """
    obs = host.bring_up()
    dt = host.dt
    n = round(cfg.period_s * cfg.periods / dt)
    est: Estimate | None = None
    ts, qs, us = [], [], []
    for k in range(n + 1):
        t = k * dt
        est = host.estimate(obs, est)
        if k > 0 and obs.state != State.ENABLED:
            host.event("abort", "device-not-enabled", obs.state.name.lower())
            break
        ts.append(t)
        qs.append([shank_angle + est.q[0, 1], est.q[0, 2]])
        u = excitation(t, cfg)
        us.append(u if instruments is None else instruments.torque(u))
        if sink is not None:
            sink(_row(host, t, obs, est, np.tile(u, (2, 1)), np.zeros((2, 2), bool), 0.0))
        if k == n:
            break
        if k == 0:
            host.send_control(Command.ENABLE)
        host.send_torques(np.tile(u, (2, 1)))
        obs = host.wait()
    if host.state == State.ENABLED:
        host.send_control(Command.DISABLE)
        host.wait()
    return {"t_s": np.asarray(ts), "q_rad": np.asarray(qs), "u_nm": np.asarray(us)}
