r"""Nonlinear MPC (``type: mpc``): re-plan the stand-up from the measured state every period.

Every ``period_s`` the law takes one real-time iteration (:mod:`orthosis_cli.control.rti`) of the
optimal-control problem over the next ``intervals`` x ``interval_s`` from the measured state, within
the torque limit, the knee threshold and the support region (each less its margin), and holds the
first interval's torque until the next period.  A QP that fails gives the upright LQR's torque for
that period (a fallback, counted).  Each solve's wall time and QP iterations are recorded
(:attr:`MPCLaw.solves`); one longer than the period is an overrun, counted, and with
``overrun: fault`` an error that stops the run.

A controller file::

    type: mpc
    mpc:
      intervals: 25
      interval_s: 0.02
      period_s: 0.01

The law is sampled, not a function of the state: ``simulate``, ``viability`` and ``robustness`` run
it period by period with the torque held (:mod:`orthosis_cli.sim.sampled`), and the rig's host calls it
each of its periods (a period between re-plans holds the torque).  A design's candidates run in the
compiled engine, which cannot run it; ``analyze`` examines the upright LQR of its terminal cost.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import threading
import weakref
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.config import Matrix, diagonal, non_negative, positive, positive_definite, require
from orthosis_cli.control import kinds
from orthosis_cli.control.controllers import ControllerSpec, StaticLaw
from orthosis_cli.errors import ConfigError, RigError
from orthosis_cli.model import Model
from orthosis_cli.model.model import Q0
from orthosis_cli.model.plant import PlantOptions

Array = NDArray[Any]

#: upright at rest: the state the MPC regulates to (tracking.py's is not importable here: it imports controllers)
X_UPRIGHT = np.concatenate([Q0, np.zeros(3)])


@dataclass(frozen=True)
class MPCSolver:
    """The QP solver of each iteration and how the linearisation runs.

    ``qp``: ``hpipm`` (the stage-structured interior-point method), ``daqp`` or ``qrqp`` (general sparse
    or dense QPs, slower: ``benchmarks/bench_mpc_rti.py``).  ``inf_bound`` replaces an infinite bound for HPIPM.
    ``compile``: generate the linearisation as C and compile it once (cached by its digest; needs a C
    compiler), else CasADi's virtual machine evaluates it (about 12x slower; a whole step 2.3x).
    """

    qp: Literal["hpipm", "daqp", "qrqp"] = "hpipm"
    max_iter: int = 100
    #: SQP steps a period at most (1: the real-time iteration); fewer once a step moves the torque to apply by
    #: less than ``sqp_step_tol`` Nm
    sqp_iterations: int = 1
    sqp_step_tol: float = 0.05
    inf_bound: float = 1.0e4
    compile: bool = True

    def __post_init__(self) -> None:
        require(self.max_iter >= 1, "max_iter", f"must be >= 1, got {self.max_iter!r}")
        require(self.sqp_iterations >= 1, "sqp_iterations", f"must be >= 1, got {self.sqp_iterations!r}")
        positive(self.sqp_step_tol, "sqp_step_tol")
        positive(self.inf_bound, "inf_bound")


@dataclass(frozen=True)
class MPCParams:
    """The ``mpc`` section of a controller file (the defaults are ``configs/paper/mpc.yaml``'s)."""

    intervals: int = 25
    interval_s: float = 0.02
    substeps: int = 2
    #: how often it re-plans, s; a whole number of periods divides ``interval_s``
    period_s: float = 0.01
    torque_limit_nm: float = 17.2
    hyperextension_deg: float = 2.0
    knee_margin_deg: float = 0.5
    zmp_margin_m: float = 0.005
    #: the path constraints are soft: each violation costs ``slack_l1`` |s| + ``slack_l2`` s^2 (an exact penalty)
    slack_l1: float = 1.0e3
    slack_l2: float = 1.0e5
    Q: Matrix = diagonal((1000.0, 1000.0, 1000.0, 20.0, 20.0, 20.0))
    R: Matrix = diagonal((10.0, 10.0))
    terminal_friction_mode: str = "viscous"
    plant: PlantOptions = field(default_factory=PlantOptions)
    solver: MPCSolver = field(default_factory=MPCSolver)
    #: a solve longer than ``period_s``: ``count`` it, or ``fault`` (an error that stops the run)
    overrun: Literal["count", "fault"] = "count"
    #: solve in a process beside the caller's: each re-plan applies the torque solved during the period
    #: before, from the state predicted to this re-plan (the prediction model over one period), so the caller
    #: does not wait for the solve (a thread would: CasADi's calls hold Python's GIL)
    asynchronous: bool = False

    def __post_init__(self) -> None:
        require(self.intervals >= 1, "intervals", f"must be >= 1, got {self.intervals!r}")
        require(self.substeps >= 1, "substeps", f"must be >= 1, got {self.substeps!r}")
        positive(self.interval_s, "interval_s")
        positive(self.period_s, "period_s")
        ratio = self.interval_s / self.period_s
        require(
            abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1,
            "period_s",
            f"must divide interval_s {self.interval_s:g} a whole number of times, got {self.period_s:g}",
        )
        positive(self.torque_limit_nm, "torque_limit_nm")
        positive(self.hyperextension_deg, "hyperextension_deg")
        non_negative(self.knee_margin_deg, "knee_margin_deg")
        non_negative(self.zmp_margin_m, "zmp_margin_m")
        positive(self.slack_l1, "slack_l1")
        positive(self.slack_l2, "slack_l2")
        positive_definite(self.Q, 6, "Q")
        positive_definite(self.R, 2, "R")
        # here, not at the top: linearize imports controllers, which registers this kind on import
        from orthosis_cli.control.linearize import FRICTION_MODES

        require(
            self.terminal_friction_mode in FRICTION_MODES,
            "terminal_friction_mode",
            f"expected one of {', '.join(FRICTION_MODES)}, got {self.terminal_friction_mode!r}",
        )

    @property
    def periods_per_interval(self) -> int:
        """Re-plans per interval of the horizon."""
        return round(self.interval_s / self.period_s)


@dataclass(frozen=True)
class Solve:
    """One period's solve: when (s, the law's time), which leg, its wall time, the QP's iterations, success."""

    t: float
    leg: int
    seconds: float
    iterations: int
    ok: bool


def timing(seconds: ArrayLike, iterations: ArrayLike, ok: ArrayLike, period_s: float) -> dict[str, Any]:
    """The solve-time distribution: count, median, 99th percentile and worst (ms), overruns, fallbacks.

    Parameters
    ----------
    seconds, iterations, ok : array_like
        Each solve's wall time (s), QP iterations and success.
    period_s : float
        The period a solve must fit in, s.
    """
    ms = np.asarray(seconds, dtype=float) * 1e3
    if ms.size == 0:
        return {"solves": 0}
    return {
        "solves": int(ms.size),
        "solve_median_ms": float(np.median(ms)),
        "solve_p99_ms": float(np.percentile(ms, 99)),
        "solve_worst_ms": float(ms.max()),
        "solve_iterations_median": float(np.median(np.asarray(iterations))),
        "solve_overruns": int(np.sum(ms > period_s * 1e3)),
        "solve_fallbacks": int(np.sum(~np.asarray(ok, dtype=bool))),
        "period_ms": period_s * 1e3,
    }


#: held while a law builds its problem (two threads building at once crashed CasADi)
_BUILDING = threading.Lock()


class MPCLaw(StaticLaw):
    """The law: one RTI per leg and period, the torque held in between.

    Parameters
    ----------
    model : Model
        The prediction model's model.
    params : MPCParams
        The controller's parameters.
    """

    name = "mpc"

    def __init__(self, model: Model, params: MPCParams) -> None:
        from orthosis_cli.control.rti import RTI, Problem  # CasADi is loaded only by a law that needs it

        self.model, self.params = model, params
        p = params
        self.period_s = p.period_s
        problem = Problem(
            intervals=p.intervals, interval_s=p.interval_s, substeps=p.substeps,
            torque_limit_nm=p.torque_limit_nm, hyperextension_rad=math.radians(p.hyperextension_deg),
            knee_margin_rad=math.radians(p.knee_margin_deg), zmp_margin_m=p.zmp_margin_m,
            slack_l1=p.slack_l1, slack_l2=p.slack_l2,
            Q=np.array(p.Q, dtype=float), R=np.array(p.R, dtype=float),
            terminal_friction_mode=p.terminal_friction_mode, plant=p.plant, qp=p.solver.qp,
            qp_inf=p.solver.inf_bound, qp_max_iter=p.solver.max_iter, compile=p.solver.compile,
        )  # fmt: skip
        with _BUILDING:  # CasADi's expression graphs are not thread-safe: chunks in threads each build a law
            self.rti = RTI(model, problem)
        self.K_upright = self.rti.K_upright
        #: every command's bound, Nm
        self.torque_limit_nm = p.torque_limit_nm
        self._pool: _Solver | None = None  # an asynchronous law's solver process
        self.reset()
        if p.asynchronous:
            self._worker()  # started (seconds: CasADi, the law) before a run's clock, not at its first re-plan

    def __reduce__(self) -> tuple[Any, tuple[Model, MPCParams]]:
        # a worker process makes its own solver (the compiled linearisation comes from the disk cache)
        return (MPCLaw, (self.model, self.params))

    def fresh(self) -> MPCLaw:
        """A law of the same parameters with its own solver memory (one per thread: CasADi's is not shared)."""
        return MPCLaw(self.model, self.params)

    def reset(self) -> None:
        """Forget the guesses, the held torques and the record (a new run)."""
        pending = getattr(self, "_pending", None)
        if pending is not None:
            pending.result()  # a solve in flight: its answer is dropped with the guesses
        if self._pool is not None:
            self._pool.reset()
        self._pending: _Pending | None = None
        #: asynchronous re-plans whose solve had not finished when its torque was due
        self.late = 0
        self.solves: list[Solve] = []
        self._z: list[Array] = []
        self._u: Array | None = None
        self._period = -1
        self._interval = 0

    def _solve(self, leg: int, x: Array, t: float) -> Array:
        if leg >= len(self._z):
            self._z.append(self.rti.initial(x))
        seconds, iterations, sv = 0.0, 0, self.params.solver
        for _ in range(sv.sqp_iterations):
            step = self.rti.step(self._z[leg], x)
            moved = float(np.abs(self.rti.first_torque(step.z) - self.rti.first_torque(self._z[leg])).max())
            self._z[leg] = step.z
            seconds, iterations = seconds + step.seconds, iterations + step.iterations
            if not step.ok or moved < sv.sqp_step_tol:
                break
        self.solves.append(Solve(t, leg, seconds, iterations, step.ok))
        if seconds > self.period_s and self.params.overrun == "fault":
            raise RigError(
                f"mpc: a solve took {seconds * 1e3:.2f} ms, longer than the period of "
                f"{self.period_s * 1e3:g} ms (overrun: fault)"
            )
        lim = self.params.torque_limit_nm
        # an interior-point solution may sit a rounding error past its bound: the command never does
        u = self.rti.first_torque(step.z) if step.ok else -self.K_upright @ (x - X_UPRIGHT)
        return np.clip(u, -lim, lim)

    def torques(self, q: ArrayLike, qd: ArrayLike, z: ArrayLike | None = None, t: ArrayLike | None = None) -> Array:
        """The held torques (..., 2): re-planned from these states when ``t`` starts a new period.

        ``t`` is the time since the law started, s (a time earlier than the last restarts the law).
        Without it every call is a new period.

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3): one problem per leading index
            (one for all when they are equal).
        z : array_like, optional
            Not used (the law has no integrator states).
        t : array_like, optional
            A scalar time, s.
        """
        x = np.concatenate(np.broadcast_arrays(np.asarray(q, dtype=float), np.asarray(qd, dtype=float)), axis=-1)
        shape = x.shape[:-1]
        legs = x.reshape(-1, 6)
        tt = None if t is None else float(np.asarray(t, dtype=float).ravel()[0])
        period = self._period + 1 if tt is None else math.floor(tt / self.period_s + 1e-6)
        if period < self._period:
            self.reset()
        if self._u is None or period != self._period or self._u.shape[0] != legs.shape[0]:
            when = period * self.period_s if tt is None else tt
            if not self.params.asynchronous:
                self._u = self._replan(period, legs, when)
            else:
                self._u = self._collect(period, legs, when)
                # the next re-plan's state as the prediction model sees it, this torque held over the period
                ahead = np.array([self._predict(leg, u) for leg, u in zip(legs, self._u, strict=True)])
                self._pending = self._worker().submit(period + 1, ahead, when + self.period_s)
            self._period = period
        return self._u.reshape(*shape, 2).copy()

    def _replan(self, period: int, legs: Array, when: float) -> Array:
        """Each leg's torque for re-plan ``period`` from states ``legs`` (shifting the guesses on to its interval)."""
        interval = period // self.params.periods_per_interval
        for _ in range(min(max(interval - self._interval, 0), self.params.intervals)):
            self._z = [self.rti.shift(zl) for zl in self._z]
        self._interval = interval
        if len(legs) > 1 and np.all(legs == legs[0]):
            # legs that report the same state (the rig's rigid coupling) have the same problem: one solve
            return np.repeat(self._solve(0, legs[0], when)[None], len(legs), axis=0)
        return np.array([self._solve(i, leg, when) for i, leg in enumerate(legs)])

    def _collect(self, period: int, legs: Array, when: float) -> Array:
        """The asynchronous torque due now: the solve started a re-plan ago, else (the first) one from these states."""
        pending, self._pending = self._pending, None
        if pending is None:  # the first: the child solves it too, so that its guesses are warm from here on
            pending = self._worker().submit(period, legs, when)
        if not pending.done():
            self.late += 1
        u, solves = pending.result()
        self.solves.extend(solves)
        if u.shape[0] != legs.shape[0]:  # the legs changed (a new run's first call): from these states
            u, solves = self._worker().submit(period, legs, when).result()
            self.solves.extend(solves)
        return u

    def _predict(self, x: Array, u: Array) -> Array:
        """The state one period on, ``u`` held: one RK4 step of the prediction model (as each substep of the OCP's)."""
        return np.asarray(self.rti.advance(x, u, self.period_s)).ravel()

    def timing(self) -> dict[str, Any]:
        """:func:`timing` of this run's solves (and, asynchronous, how many were late)."""
        r = self.solves
        out = timing([s.seconds for s in r], [s.iterations for s in r], [s.ok for s in r], self.period_s)
        if self.params.asynchronous:
            out["solve_late"] = self.late
        return out

    def signals(self, q: ArrayLike, qd: ArrayLike) -> dict[str, Array]:
        """No internal quantities of the state alone: an empty mapping.

        Parameters
        ----------
        q, qd : array_like
            Not used.
        """
        return {}

    def jacobians(self) -> tuple[Array, Array]:
        """P and D of the upright LQR of the terminal cost (what ``analyze`` linearises)."""
        K = self.K_upright
        return -K[:, :3], -K[:, 3:]

    def pack(self, c: Array, layout: Mapping[str, int]) -> None:
        """Refused: the compiled engine runs laws of the state, and this one solves an OCP each period.

        (``viability`` and ``robustness`` do not pack it: :mod:`orthosis_cli.sim.sampled` runs it period by period.)

        Parameters
        ----------
        c : ndarray
            The engine's controller vector.
        layout : mapping
            Its offsets and codes.
        """
        raise ConfigError(
            "controller type 'mpc' re-plans each period: simulate, viability, robustness and run-rig run it period "
            "by period; the compiled engine of a design's candidates cannot"
        )

    def _worker(self) -> _Solver:
        if self._pool is None:
            self._pool = _Solver(self.model, dataclasses.replace(self.params, asynchronous=False))
            weakref.finalize(self, self._pool.close)
        return self._pool


def _make(spec: ControllerSpec, model: Model) -> MPCLaw:
    return MPCLaw(model, spec.params)


KIND = kinds.register(
    kinds.ControllerKind(
        "mpc",
        _make,
        section="mpc",
        params=MPCParams,
        summary="nonlinear MPC: one real-time iteration of the stand-up's OCP per period (CasADi, HPIPM)",
    )
)


class _Solver:
    """An asynchronous law's solver process: a synchronous law of its own, its guesses kept between calls.

    A pipe, not an executor: an executor's hand-over thread runs at the normal priority, and a loaded
    machine starved it while the rig's host ran at a real-time one.
    """

    def __init__(self, model: Model, params: MPCParams) -> None:
        import multiprocessing as mp

        ctx = mp.get_context("spawn")  # a child never inherits the host's locks or open files
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_solver_main, args=(child, model, params), daemon=True, name="mpc-solve")
        self.proc.start()
        child.close()
        self._answer()  # built (CasADi, the compiled linearisation): seconds, before any run's clock starts

    def _answer(self) -> Any:
        try:
            ok, value = self.conn.recv()
        except EOFError:
            raise RigError("mpc: the solver process ended unexpectedly") from None
        if not ok:
            raise value
        return value

    def submit(self, period: int, legs: Array, when: float) -> _Pending:
        """Start re-plan ``period`` from states ``legs``; its answer is the returned handle's."""
        self.conn.send(("replan", (period, legs, when)))
        return _Pending(self)

    def reset(self) -> None:
        """Forget the guesses (a new run)."""
        self.conn.send(("reset", ()))
        self._answer()

    def close(self) -> None:
        """Stop the process."""
        with contextlib.suppress(OSError, ValueError):  # already gone
            self.conn.send(("stop", ()))
        self.proc.join(timeout=5)
        if self.proc.is_alive():
            self.proc.kill()
        self.conn.close()


class _Pending:
    """A re-plan in flight: ``done()`` without waiting, ``result()`` its torques and solve records (once)."""

    def __init__(self, solver: _Solver) -> None:
        self.solver = solver

    def done(self) -> bool:
        return bool(self.solver.conn.poll())

    def result(self) -> tuple[Array, list[Solve]]:
        return cast(tuple[Array, list[Solve]], self.solver._answer())


def _solver_main(conn: Any, model: Model, params: MPCParams) -> None:
    import os

    law = MPCLaw(model, params)
    conn.send((True, None))
    while True:
        try:
            what, args = conn.recv()
        except EOFError:
            return
        if what == "stop":
            return
        _follow_scheduler(os)
        try:
            if what == "reset":
                law.reset()
                conn.send((True, None))
            else:
                before = len(law.solves)
                u = law._replan(*args)
                conn.send((True, (u, law.solves[before:])))
        except Exception as exc:  # the host re-raises it (an overrun with overrun: fault, say)
            conn.send((False, exc))


def _follow_scheduler(os: Any) -> None:
    """Run at the parent's real-time class, one priority below it, once the rig's host has taken it."""
    if not hasattr(os, "sched_getscheduler"):
        return
    try:
        theirs = os.sched_getscheduler(os.getppid())
        if theirs in (os.SCHED_FIFO, os.SCHED_RR) and os.sched_getscheduler(0) != theirs:
            prio = max(os.sched_getparam(os.getppid()).sched_priority - 1, 1)
            os.sched_setscheduler(0, theirs, os.sched_param(prio))
    except OSError:  # not permitted: the normal class
        pass
