r"""Crouch-to-stand in simulation (Sect. 4.1): one closed-loop trajectory and its metrics.

:func:`simulate` integrates the closed loop of Fig. 8 — the plant
(:class:`~orthosis_cli.model.plant.Plant`: Eq. 1 with the foot torque
:math:`u_1 = -M_a` of Eq. 8 and the non-nominal terms of Eq. 12) driven by a
controller (Eq. 15, 16 or 25) — from a balanced initial condition (Eq. 21), and
evaluates the metrics of :mod:`orthosis_cli.sim.metrics` on the sampled
trajectory.  The default start is the crouched condition of Sect. 4.1:
:math:`q - q_0 = [\approx 4, -23.6, 54.0]` deg with the ankle solved for balance.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from orthosis_cli import artefacts, limits
from orthosis_cli.config import finite, positive, require
from orthosis_cli.control.controllers import Controller, for_start
from orthosis_cli.errors import ArtefactError, ConfigError
from orthosis_cli.model import Model
from orthosis_cli.model.plant import Plant, PlantOptions
from orthosis_cli.sim import kernel, sampled
from orthosis_cli.sim.integrate import ClosedLoop
from orthosis_cli.sim.metrics import Metrics, MetricThresholds, trajectory_metrics
from orthosis_cli.sim.scenario import Scenario

Array = NDArray[Any]

TRAJECTORY_KIND = artefacts.TRAJECTORY_KIND

#: the crouched, balanced start of Sect. 4.1 (knee, hip; the ankle follows from Eq. 21)
CROUCHED_KNEE_DEG = -23.6
CROUCHED_HIP_DEG = 54.0


@dataclass(frozen=True)
class InitialCondition:
    """Joint angles relative to upright (deg) and joint speeds (deg/s).

    ``ankle_deg`` null: solve Eq. 21 for the balanced ankle angle.
    """

    knee_deg: float = CROUCHED_KNEE_DEG
    hip_deg: float = CROUCHED_HIP_DEG
    ankle_deg: float | None = None
    velocities_deg_s: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("knee_deg", "hip_deg", "ankle_deg"):
            value = getattr(self, name)
            if value is not None:
                finite(value, name)
                # a joint angle is a direction: beyond a full turn either way it is a typo, not a start
                require(abs(value) <= 360.0, name, f"must be within [-360, 360] deg of upright, got {value:g}")
        for i, v in enumerate(self.velocities_deg_s):
            finite(v, f"velocities_deg_s[{i}]")

    def state(self, model: Model) -> Array:
        """x0 = [q1, q2, q3, qd1, qd2, qd3] (rad, rad/s); raises ModelError without a balanced ankle.

        Parameters
        ----------
        model : Model
            The identified model; solves Eq. 21 for the ankle when ``ankle_deg`` is null.
        """
        knee = math.radians(self.knee_deg)
        hip = math.radians(self.hip_deg)
        if self.ankle_deg is None:
            q1 = float(model.balanced_ankle(knee, hip))
        else:
            q1 = math.pi / 2 + math.radians(self.ankle_deg)
        return np.array([q1, knee, hip, *np.radians(self.velocities_deg_s)])


#: bytes per output sample: states, accelerations, torques, momentum, ZMP and the signals, float64 (an estimate)
SAMPLE_BYTES = 8 * 40


@dataclass(frozen=True)
class IntegratorSettings:
    """``rk4``: fixed step ``dt_s`` (the viability engine's scheme); others: scipy ``solve_ivp``."""

    method: Literal["rk4", "RK45", "DOP853", "LSODA", "Radau", "BDF"] = "rk4"
    dt_s: float = 1e-3
    rtol: float = 1e-8
    atol: float = 1e-10
    sample_rate_hz: float = 1000.0

    def __post_init__(self) -> None:
        positive(self.dt_s, "dt_s")
        positive(self.rtol, "rtol")
        positive(self.atol, "atol")
        positive(self.sample_rate_hz, "sample_rate_hz")
        # the rig's sensors sample at 1 kHz: below 1 Hz a motion is a handful of samples (5e-324: exit 70);
        # a rate too high is the sample limit's to refuse
        require(self.sample_rate_hz >= 1.0, "sample_rate_hz", f"must be at least 1 Hz, got {self.sample_rate_hz!r}")
        if self.method == "rk4":
            per_sample = 1.0 / (self.sample_rate_hz * self.dt_s)
            limits.guard(
                "steps", per_sample, "dt_s", f"one sample of 1/{self.sample_rate_hz:g} Hz at dt_s {self.dt_s:g} s"
            )
            ratio = 1.0 / (self.sample_rate_hz * self.dt_s)
            require(
                abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1,
                "sample_rate_hz",
                f"with method rk4 the sample interval must be a whole number of steps dt_s={self.dt_s:g}, "
                f"got {self.sample_rate_hz:g} Hz",
            )


@dataclass(frozen=True)
class SimulateConfig:
    """Body of ``configs/paper/simulate.yaml``."""

    initial: InitialCondition = field(default_factory=InitialCondition)
    duration_s: float = 5.0
    plant: PlantOptions = field(default_factory=PlantOptions)
    integrator: IntegratorSettings = field(default_factory=IntegratorSettings)
    thresholds: MetricThresholds = field(default_factory=MetricThresholds)

    def __post_init__(self) -> None:
        positive(self.duration_s, "duration_s")
        n = self.duration_s * self.integrator.sample_rate_hz
        rate = self.integrator.sample_rate_hz
        limits.guard("samples", n + 1, "integrator.sample_rate_hz", f"duration_s {self.duration_s:g} at {rate:g} Hz")
        limits.guard(
            "memory_mb",
            (n + 1) * SAMPLE_BYTES / 2**20,
            "integrator.sample_rate_hz",
            f"the trajectory of duration_s {self.duration_s:g} at {rate:g} Hz",
        )
        # the samples must divide the horizon (an adaptive integrator has no step); rk4's steps divide a sample
        self.scenario.check(step_limit=False)
        if self.integrator.method == "rk4":
            Scenario(self.duration_s, self.integrator.dt_s, self.plant, self.thresholds, "integrator.dt_s").check()

    @property
    def scenario(self) -> Scenario:
        """The horizon at the sample interval, the plant and the thresholds of the run."""
        rate = self.integrator.sample_rate_hz
        return Scenario(
            self.duration_s,
            1.0 / rate,
            self.plant,
            self.thresholds,
            "integrator.sample_rate_hz",
            f"samples at {rate:g} Hz",
        )


@dataclass
class Trajectory:
    """A sampled closed-loop trajectory: ``u`` columns are [ankle (foot), knee, hip] applied torques."""

    t: Array
    q: Array
    qd: Array
    qdd: Array
    u: Array
    L: Array
    zmp: Array
    signals: dict[str, Array]
    metrics: Metrics
    controller: str = ""
    support: tuple[float, float] = (-0.035, 0.110)
    #: a sampled law's solves (``t``, ``seconds``, ``iterations``, ``ok``; :func:`solve_record`), else empty
    solves: dict[str, Array] = field(default_factory=dict)


def sample_times(cfg: SimulateConfig) -> Array:
    """Output sample times, s: 0 to ``duration_s`` inclusive at ``integrator.sample_rate_hz``.

    Parameters
    ----------
    cfg : SimulateConfig
        Horizon and sample rate.
    """
    n = round(cfg.duration_s * cfg.integrator.sample_rate_hz)
    return np.arange(n + 1) / cfg.integrator.sample_rate_hz


def integrate_states(loop: ClosedLoop, x0: Array, cfg: SimulateConfig) -> Array:
    """States at :func:`sample_times`, shape (T, 6), or (T, 9) with the integrator states of a law that has them.

    ``rk4`` steps the compiled copy of the closed loop (:func:`orthosis_cli.sim.kernel.run_trajectory`,
    the same steps as :func:`~orthosis_cli.sim.integrate.rk4` on ``loop`` and pinned to it by the
    tests); the scipy methods integrate ``loop`` itself.

    Parameters
    ----------
    loop : ClosedLoop
        The plant and the controller.
    x0 : ndarray
        The initial state (6,).
    cfg : SimulateConfig
        Horizon, integrator and sample rate.
    """
    s = cfg.integrator
    t = sample_times(cfg)
    n = loop.n_states
    if s.method == "rk4":
        every = round(1.0 / (s.sample_rate_hz * s.dt_s))
        n_steps = (len(t) - 1) * every
        p, c = kernel.pack(loop.plant, loop.controller)
        return kernel.run_trajectory(np.asarray(x0, dtype=float)[:6], p, c, s.dt_s, n_steps, every)[:, :n]
    from scipy.integrate import solve_ivp

    # the integrators start at zero; their limit acts through the rate (no step to clamp after)
    xa = np.concatenate([np.asarray(x0, dtype=float)[:6], np.zeros(n - 6)])
    sol = solve_ivp(loop.rhs, (0.0, float(t[-1])), xa, method=s.method, t_eval=t, rtol=s.rtol, atol=s.atol)
    if not sol.success:
        raise ConfigError(f"integrator.method {s.method}: integration failed ({sol.message})")
    return np.asarray(sol.y.T)


def simulate(model: Model, controller: Controller, cfg: SimulateConfig = SimulateConfig()) -> Trajectory:
    """Simulate the closed loop from ``cfg.initial`` for ``cfg.duration_s`` and compute the metrics.

    Parameters
    ----------
    model : Model
        The identified model: the plant, its balanced start and its support region.
    controller : Controller
        The control law on knee and hip.
    cfg : SimulateConfig
        Initial condition, horizon, plant options, integrator and metric thresholds.
    """
    x0 = cfg.initial.state(model)
    controller = for_start(controller, x0)  # a plan library's pick for this start
    loop = ClosedLoop(Plant(model, cfg.plant), controller)
    t = sample_times(cfg)
    solves: dict[str, Array] = {}
    if sampled.is_sampled(controller):
        X, U = sampled_states(loop, x0, cfg)
        out = loop.outputs_of(X, U)
        solves = solve_record(controller)
    else:
        X = integrate_states(loop, x0, cfg)
        out = loop.outputs(X, t)
    q, qd = X[:, :3], X[:, 3:6]
    a = model.params.assumptions
    support = (a.support_heel_m, a.support_toe_m)
    metrics = trajectory_metrics(t, q, out["u"][:, 1:], out["zmp"], support, cfg.thresholds)
    signals = {k: np.asarray(v) for k, v in controller.signals(q, qd).items()}
    if X.shape[1] > 6:
        for j, name in enumerate(("integral_ankle", "integral_knee", "integral_hip")):
            signals[name] = X[:, 6 + j]
    return Trajectory(
        t=t,
        q=q,
        qd=qd,
        qdd=out["qdd"],
        u=out["u"],
        L=out["L"],
        zmp=out["zmp"],
        signals=signals,
        metrics=metrics,
        controller=controller.name,
        support=support,
        solves=solves,
    )


def sampled_states(loop: ClosedLoop, x0: Array, cfg: SimulateConfig) -> tuple[Array, Array]:
    """States at :func:`sample_times` (T, 6) and the torques held at each (T, 2), for a sampled law.

    The law (one with a ``period_s``: the MPC) is asked for its torques at the start of each of its
    periods, from the state there, and the compiled plant runs with them held
    (:func:`orthosis_cli.sim.sampled.run`; ``tests/test_mpc.py`` pins it to RK4 on ``Plant.accel``).

    Parameters
    ----------
    loop : ClosedLoop
        The plant and the law.
    x0 : ndarray
        The initial state (6,).
    cfg : SimulateConfig
        Horizon, integrator (``rk4``; its step must divide the law's period) and sample rate.
    """
    s = cfg.integrator
    if s.method != "rk4":
        raise ConfigError(f"integrator.method: a sampled law ({loop.controller.name}) runs on rk4, got {s.method}")
    sampled.steps_per_period(loop.controller, s.dt_s, "integrator.dt_s")
    every = round(1.0 / (s.sample_rate_hz * s.dt_s))
    n_steps = (len(sample_times(cfg)) - 1) * every
    rec = sampled.run(loop.controller, kernel.pack_plant(loop.plant), x0, s.dt_s, n_steps)[::every]
    return rec[:, :6], rec[:, 17:19]


def solve_record(controller: Controller) -> dict[str, Array]:
    """A sampled law's solves as arrays: ``t`` (s), ``seconds``, ``iterations``, ``ok``, and its ``period_s``.

    Empty for a law that keeps no record.

    Parameters
    ----------
    controller : Controller
        The law (an MPC keeps its :attr:`~orthosis_cli.control.mpc.MPCLaw.solves`).
    """
    solves = getattr(controller, "solves", None)
    if not solves:
        return {}
    return {
        "t": np.array([r.t for r in solves]),
        "seconds": np.array([r.seconds for r in solves]),
        "iterations": np.array([r.iterations for r in solves]),
        "ok": np.array([r.ok for r in solves]),
        "period_s": np.array(float(controller.period_s)),  # type: ignore[attr-defined]
    }


def write_trajectory(path: str | Path, traj: Trajectory, prov: Any, overwrite: bool = False) -> Path:
    """Write a trajectory artefact (kind ``orthosis/trajectory``).

    Parameters
    ----------
    path : str or Path
        The HDF5 file to write.
    traj : Trajectory
        The sampled trajectory and its metrics.
    prov : Provenance
        The artefact's kind and provenance, written as root attributes.
    overwrite : bool
        Replace an existing file.
    """
    with artefacts.write_h5(path, prov, overwrite) as fh:
        fh["t"] = traj.t
        fh["t"].attrs["units"] = "s"
        for name, unit in (("q", "rad"), ("qd", "rad/s"), ("qdd", "rad/s^2")):
            fh[name] = traj.q if name == "q" else traj.qd if name == "qd" else traj.qdd
            fh[name].attrs["units"] = unit
            fh[name].attrs["columns"] = "ankle,knee,hip"
        fh["u"] = traj.u
        fh["u"].attrs["units"] = "Nm"
        fh["u"].attrs["columns"] = "ankle (foot on shank),knee,hip"
        fh["L"] = traj.L
        fh["L"].attrs["units"] = "kg m^2/s"
        fh["zmp"] = traj.zmp
        fh["zmp"].attrs["units"] = "m, anterior-positive, about the ankle"
        fh["zmp"].attrs["support_m"] = np.asarray(traj.support)
        grp = fh.create_group("signals")
        for k, v in traj.signals.items():
            grp[k] = v
        met = fh.create_group("metrics")
        d = traj.metrics.as_dict()
        for k, v in d.items():
            met.attrs[k] = np.nan if v is None else v
        met.attrs["json"] = json.dumps(d)
        fh.attrs["controller"] = traj.controller
        if traj.solves:
            sol = fh.create_group("solves")
            for k, v in traj.solves.items():
                sol[k] = v
            sol["seconds"].attrs["units"] = "s"
    return Path(path)


def read_trajectory(path: str | Path) -> Trajectory:
    """A :class:`Trajectory` from an ``orthosis/trajectory`` artefact.

    Parameters
    ----------
    path : str or Path
        The HDF5 file that ``orthosis simulate --out`` wrote.
    """
    with artefacts.open_h5(path, TRAJECTORY_KIND) as fh:
        try:
            d = json.loads(fh["metrics"].attrs["json"])
            vals: dict[str, Any] = {k: (math.nan if v is None else v) for k, v in d.items()}
            metrics = Metrics(**vals)
            support = tuple(float(v) for v in fh["zmp"].attrs["support_m"])
            return Trajectory(
                t=fh["t"][()],
                q=fh["q"][()],
                qd=fh["qd"][()],
                qdd=fh["qdd"][()],
                u=fh["u"][()],
                L=fh["L"][()],
                zmp=fh["zmp"][()],
                signals={k: fh["signals"][k][()] for k in fh["signals"]},
                metrics=metrics,
                controller=str(fh.attrs.get("controller", "")),
                support=(support[0], support[1]),
                solves={k: fh["solves"][k][()] for k in fh["solves"]} if "solves" in fh else {},
            )
        except KeyError as exc:
            raise ArtefactError(f"{path}: trajectory artefact lacks {exc}") from None
