"""The config of ``orthosis plan`` (``configs/paper/plan.yaml``).

Horizon, plant, thresholds, torque limit, collocation, solver and replay have the meaning they have in
a savable config (:mod:`orthosis_cli.savable.config`): a plan is a savable problem of one start with
back-off margins.  ``margins`` lists the margin levels tried, tight (largest back-offs) first;
``tvlqr`` holds the weights of the time-varying LQR about the plan, the terminal (upright) LQR and the
knot spacing of the stored gain table; ``check`` the nominal tracking run the command reports.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from orthosis_cli import limits
from orthosis_cli.config import FieldError, Matrix, diagonal, non_negative, positive, positive_definite, require
from orthosis_cli.control.linearize import FRICTION_MODES
from orthosis_cli.model import actuators
from orthosis_cli.model.plant import PlantOptions
from orthosis_cli.savable.config import CollocationConfig, Margins, ReplayConfig, SavableConfig, SolverConfig
from orthosis_cli.sim.metrics import MetricThresholds

Array = NDArray[Any]


#: the fields of a margin level, in the order the artefact's table stores them
MARGIN_FIELDS = ("knee_deg", "zmp_m", "band_deg", "torque_nm")


@dataclass(frozen=True)
class MarginLevel:
    """One level of back-off from the thresholds (each >= 0).

    ``knee_deg`` below the hyperextension threshold, ``zmp_m`` inside each edge of the support region,
    ``band_deg`` inside the final settling band, ``torque_nm`` below the torque limit.
    """

    knee_deg: float = 0.0
    zmp_m: float = 0.0
    band_deg: float = 0.0
    torque_nm: float = 0.0

    def __post_init__(self) -> None:
        for name in MARGIN_FIELDS:
            non_negative(getattr(self, name), name)

    def margins(self) -> Margins:
        """The transcription's margins (radians for the angles)."""
        return Margins(
            knee_rad=math.radians(self.knee_deg),
            zmp_m=self.zmp_m,
            band_rad=math.radians(self.band_deg),
            torque_nm=self.torque_nm,
        )

    def as_tuple(self) -> tuple[float, float, float, float]:
        """The four margins in the order of :data:`MARGIN_FIELDS`."""
        return (self.knee_deg, self.zmp_m, self.band_deg, self.torque_nm)


#: tight first: room for the tracked motion; the last level is savable's own problem
DEFAULT_LEVELS = (
    MarginLevel(knee_deg=1.0, zmp_m=0.025, band_deg=1.5, torque_nm=2.0),
    MarginLevel(knee_deg=0.5, zmp_m=0.015, band_deg=1.0, torque_nm=1.0),
    MarginLevel(knee_deg=0.2, zmp_m=0.008, band_deg=0.5, torque_nm=0.5),
    MarginLevel(knee_deg=0.1, zmp_m=0.002, band_deg=0.1, torque_nm=0.0),
    MarginLevel(),
)


@dataclass(frozen=True)
class PlanSolverConfig:
    """IPOPT's limits, as in a savable config (``constraint_tol``: the constraint violation IPOPT accepts).

    ``margin_max_iter`` is the iteration limit of every margin level but the last (savable's own problem,
    which keeps ``max_iter``).  A level cut there counts as one without an optimum: the levels with none
    ran to ``max_iter`` or to IPOPT's infeasibility verdict after 609-3000 iterations (21-215 s), where
    levels with one converged in tens to hundreds.  At 1000 the coarse map's library is the unlimited one
    bit for bit; at 300 one plan of its 21 changed (a level-1 optimum that took 451 iterations, its
    refinement included, was cut).  ``null``: ``max_iter`` for every level.
    """

    max_iter: int = 3000
    tol: float = 1e-6
    constraint_tol: float = 1e-6
    margin_max_iter: int | None = 1000

    def __post_init__(self) -> None:
        require(self.max_iter >= 1, "max_iter", f"must be at least 1, got {self.max_iter}")
        if self.margin_max_iter is not None:
            require(
                1 <= self.margin_max_iter <= self.max_iter,
                "margin_max_iter",
                f"must be null or from 1 to max_iter ({self.max_iter}), got {self.margin_max_iter}",
            )
        positive(self.tol, "tol")
        positive(self.constraint_tol, "constraint_tol")


@dataclass(frozen=True)
class TVLQRConfig:
    r"""The time-varying LQR about the plan and the upright LQR after it.

    ``Q`` (6x6, on the state error :math:`[q - q_{ref}; \dot q - \dot q_{ref}]`, rad and rad/s) and ``R``
    (2x2, on the torque correction, Nm) weigh the tracking.  The terminal cost-to-go is the upright
    LQR's: the stabilising solution of the continuous algebraic Riccati equation of the upright
    linearisation (:func:`orthosis_cli.control.linearize.linear_plant` with ``terminal_friction_mode``)
    with weights ``terminal_Q``, ``terminal_R`` (null: ``Q``, ``R``).  The gains are stored every
    ``knot_dt_s`` seconds; the Riccati ODE is integrated by ``solve_ivp`` (``riccati_method``,
    ``rtol``, ``atol``).
    """

    Q: Matrix = diagonal((1000.0, 1000.0, 1000.0, 20.0, 20.0, 20.0))
    R: Matrix = diagonal((1.0, 1.0))
    terminal_Q: Matrix | None = None
    terminal_R: Matrix | None = None
    terminal_friction_mode: str = "viscous"
    knot_dt_s: float = 0.001
    riccati_method: Literal["LSODA", "DOP853", "RK45", "Radau", "BDF"] = "LSODA"
    rtol: float = 1e-10
    atol: float = 1e-10

    def __post_init__(self) -> None:
        positive_definite(self.Q, 6, "Q")
        positive_definite(self.R, 2, "R")
        if self.terminal_Q is not None:
            positive_definite(self.terminal_Q, 6, "terminal_Q")
        if self.terminal_R is not None:
            positive_definite(self.terminal_R, 2, "terminal_R")
        require(
            self.terminal_friction_mode in FRICTION_MODES,
            "terminal_friction_mode",
            f"expected one of {', '.join(FRICTION_MODES)}, got {self.terminal_friction_mode!r}",
        )
        positive(self.knot_dt_s, "knot_dt_s")
        positive(self.rtol, "rtol")
        positive(self.atol, "atol")

    def weights(self) -> tuple[Array, Array, Array, Array]:
        """``(Q, R, terminal_Q, terminal_R)`` as arrays."""
        Q, R = np.array(self.Q, dtype=float), np.array(self.R, dtype=float)
        Qf = Q if self.terminal_Q is None else np.array(self.terminal_Q, dtype=float)
        Rf = R if self.terminal_R is None else np.array(self.terminal_R, dtype=float)
        return Q, R, Qf, Rf


@dataclass(frozen=True)
class CheckConfig:
    """The tracked plan on the plan's own (nominal) plant: ``duration_s`` of the numpy law, RK4 at ``dt_s``."""

    duration_s: float = 5.0
    dt_s: float = 1e-3

    def __post_init__(self) -> None:
        positive(self.duration_s, "duration_s")
        positive(self.dt_s, "dt_s")
        limits.guard("steps", limits.steps(self.duration_s, self.dt_s), "dt_s", f"duration_s {self.duration_s:g}")


def _whole(ratio: float) -> bool:
    return abs(ratio - round(ratio)) <= 1e-9 * max(1.0, ratio) and round(ratio) >= 1


@dataclass(frozen=True)
class PlanConfig:
    """Body of ``configs/paper/plan.yaml``."""

    duration_s: float = 3.0
    plant: PlantOptions = field(default_factory=PlantOptions)
    thresholds: MetricThresholds = field(default_factory=MetricThresholds)
    torque_limit_nm: float = 17.2
    #: the knee's and hip's speed bound of the plan (the actuators' 480 deg/s); null: none
    speed_limit_deg_s: float | None = actuators.SPEED_LIMIT_DEG_PER_S
    collocation: CollocationConfig = field(default_factory=CollocationConfig)
    solver: PlanSolverConfig = field(default_factory=PlanSolverConfig)
    replay: ReplayConfig = field(default_factory=ReplayConfig)
    margins: tuple[MarginLevel, ...] = DEFAULT_LEVELS
    tvlqr: TVLQRConfig = field(default_factory=TVLQRConfig)
    check: CheckConfig = field(default_factory=CheckConfig)

    def __post_init__(self) -> None:
        positive(self.duration_s, "duration_s")
        positive(self.torque_limit_nm, "torque_limit_nm")
        require(len(self.margins) >= 1, "margins", "must list at least one margin level")
        band = self.thresholds.settle_band_deg
        for i, level in enumerate(self.margins):
            if level.torque_nm >= self.torque_limit_nm:
                raise FieldError(
                    f"margins[{i}].torque_nm",
                    f"{level.torque_nm:g} Nm leaves no torque below torque_limit_nm ({self.torque_limit_nm:g} Nm)",
                )
            if level.band_deg >= band:
                raise FieldError(
                    f"margins[{i}].band_deg",
                    f"{level.band_deg:g} deg leaves no settling band (thresholds.settle_band_deg is {band:g} deg)",
                )
            if i:
                prev = self.margins[i - 1]
                for name in MARGIN_FIELDS:
                    if getattr(level, name) > getattr(prev, name):
                        raise FieldError(
                            f"margins[{i}].{name}",
                            f"{getattr(level, name):g} is larger than margins[{i - 1}]'s {getattr(prev, name):g}: "
                            "the levels are tried tight first, each no larger than the one before",
                        )
        knots = self.duration_s / self.tvlqr.knot_dt_s
        limits.guard("samples", knots + 1, "tvlqr.knot_dt_s", f"duration_s {self.duration_s:g}")
        if not _whole(knots):
            raise FieldError(
                "tvlqr.knot_dt_s",
                f"must divide duration_s ({self.duration_s:g} s) into a whole number of knots, "
                f"got {self.tvlqr.knot_dt_s:g}",
            )
        self.savable()  # the transcription's own checks (the mesh fits the horizon, the band is reachable)

    @property
    def knots(self) -> Array:
        """The stored gain table's times, s: every ``tvlqr.knot_dt_s`` from 0 to ``duration_s``."""
        n = round(self.duration_s / self.tvlqr.knot_dt_s)
        return np.linspace(0.0, self.duration_s, n + 1)

    def savable(self) -> SavableConfig:
        """The savable config whose transcription and replay a plan uses (its grid is not used)."""
        s = self.solver
        return SavableConfig(
            duration_s=self.duration_s,
            plant=self.plant,
            thresholds=self.thresholds,
            torque_limit_nm=self.torque_limit_nm,
            speed_limit_deg_s=self.speed_limit_deg_s,
            collocation=self.collocation,
            solver=SolverConfig(max_iter=s.max_iter, tol=s.tol, constraint_tol=s.constraint_tol),
            replay=self.replay,
        )
