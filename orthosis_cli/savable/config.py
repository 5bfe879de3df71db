"""The config of ``orthosis savable`` (``configs/paper/savable.yaml``).

Grid, horizon, plant and thresholds have the meaning they have in a viability config, so that a
savable map and a viability map of the same config describe the same cells.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.config import FieldError, non_negative, positive, require
from orthosis_cli.model import actuators
from orthosis_cli.model.plant import PlantOptions
from orthosis_cli.sim.metrics import MetricThresholds
from orthosis_cli.sim.scenario import Scenario
from orthosis_cli.sim.viability import GridConfig

Array = NDArray[Any]

SCHEMES = ("radau", "legendre")


@dataclass(frozen=True)
class CollocationConfig:
    """The transcription: ``intervals`` intervals, each with a ``degree``-point collocation polynomial.

    The mesh is graded: the first interval is ``first_interval_s`` long and the lengths grow
    geometrically to fill the horizon (``null``: equal intervals).  A crouched start collapses at
    hundreds of deg/s in its first tenth of a second, and an optimiser given coarse intervals there
    uses the collocation's error as a free manoeuvre (the replay then fails it); later the motion is
    slow.  Torques are piecewise linear between the boundaries (continuous, as a feedback law's are).
    """

    intervals: int = 40
    degree: int = 4
    scheme: str = "radau"
    first_interval_s: float | None = 0.005
    #: how many times an optimum the replay rejects is solved again on a mesh whose failing intervals are
    #: halved (:mod:`orthosis_cli.savable.refine`); 0: never
    refine_rounds: int = 2

    def __post_init__(self) -> None:
        require(self.intervals >= 2, "collocation.intervals", f"must be at least 2, got {self.intervals}")
        require(0 <= self.refine_rounds <= 6, "collocation.refine_rounds", f"must be 0..6, got {self.refine_rounds}")
        require(1 <= self.degree <= 9, "collocation.degree", f"must be 1..9, got {self.degree}")
        require(self.scheme in SCHEMES, "collocation.scheme", f"expected one of {', '.join(SCHEMES)}")
        if self.first_interval_s is not None:
            positive(self.first_interval_s, "collocation.first_interval_s")

    def mesh(self, duration_s: float) -> Array:
        """The interval boundaries over ``[0, duration_s]``, s, shape (intervals + 1,).

        Parameters
        ----------
        duration_s : float
            The horizon, s.
        """
        n = self.intervals
        h0 = self.first_interval_s
        if h0 is None or h0 * n >= duration_s:
            if h0 is not None:
                raise FieldError(
                    "collocation.first_interval_s",
                    f"{h0:g} s x {n} intervals must be shorter than the horizon ({duration_s:g} s)",
                )
            return np.linspace(0.0, duration_s, n + 1)
        # the growth ratio r with h0 (r^n - 1) / (r - 1) = duration, by bisection (monotone in r)
        lo, hi = 1.0, 2.0
        while h0 * (hi**n - 1) / (hi - 1) < duration_s:
            hi *= 2.0
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if h0 * (mid**n - 1) / (mid - 1) < duration_s:
                lo = mid
            else:
                hi = mid
        h = h0 * hi ** np.arange(n)
        t = np.concatenate([[0.0], np.cumsum(h)])
        t *= duration_s / t[-1]
        return t


@dataclass(frozen=True)
class SolverConfig:
    """IPOPT's limits.  ``constraint_tol`` is the constraint violation IPOPT accepts (rad, Nm, N m).

    ``cold_retry`` solves a cell again from the cold guess when the warm start from its neighbour
    found no optimum, before calling it infeasible or undecided.  The ``backoff_*`` margins tighten
    the knee, ZMP and final-band constraints when an optimum on the exact thresholds fails its
    replay: an optimum rides its constraints, and the replay samples between the collocation points.
    """

    max_iter: int = 3000
    tol: float = 1e-6
    constraint_tol: float = 1e-6
    cold_retry: bool = True
    backoff_knee_deg: float = 0.1
    backoff_zmp_m: float = 0.002
    backoff_band_deg: float = 0.1

    def __post_init__(self) -> None:
        require(self.max_iter >= 1, "solver.max_iter", f"must be at least 1, got {self.max_iter}")
        positive(self.tol, "solver.tol")
        positive(self.constraint_tol, "solver.constraint_tol")
        non_negative(self.backoff_knee_deg, "solver.backoff_knee_deg")
        non_negative(self.backoff_zmp_m, "solver.backoff_zmp_m")
        non_negative(self.backoff_band_deg, "solver.backoff_band_deg")


@dataclass(frozen=True)
class Margins:
    """Back-offs from the thresholds: the region a solution must stay in shrinks by these.

    ``knee_rad`` below the hyperextension threshold, ``zmp_m`` inside each edge of the support region,
    ``band_rad`` inside the final settling band, ``torque_nm`` below the torque limit.  ``savable`` uses
    the first three (``solver.backoff_*``); ``orthosis plan`` all four, so that a tracked copy of the
    solution has room to deviate.
    """

    knee_rad: float = 0.0
    zmp_m: float = 0.0
    band_rad: float = 0.0
    torque_nm: float = 0.0


@dataclass(frozen=True)
class ReplayConfig:
    """The check of a solution: each interval re-run from its start on the compiled RK4 at ``dt_s``.

    Tolerances: ``angle_tol_deg`` on the knee's hyperextension and on the final band,
    ``zmp_tol_m`` on the support region, ``speed_tol_deg_s`` on the knee's and hip's speed limit, and
    ``defect_deg`` and ``speed_defect_deg_s`` on the difference between an interval's replayed end
    state and the collocation's.
    """

    dt_s: float = 1e-3
    angle_tol_deg: float = 0.05
    zmp_tol_m: float = 0.001
    defect_deg: float = 0.1
    speed_defect_deg_s: float = 10.0
    speed_tol_deg_s: float = 1.0

    def __post_init__(self) -> None:
        positive(self.dt_s, "replay.dt_s")
        positive(self.speed_tol_deg_s, "replay.speed_tol_deg_s")
        positive(self.angle_tol_deg, "replay.angle_tol_deg")
        positive(self.zmp_tol_m, "replay.zmp_tol_m")
        positive(self.defect_deg, "replay.defect_deg")
        positive(self.speed_defect_deg_s, "replay.speed_defect_deg_s")


@dataclass(frozen=True)
class ConfirmConfig:
    """Confirming a whole map's infeasible cells (:mod:`orthosis_cli.savable.confirm`).

    ``neighbours``: solve each again from the optima of the savable cells next to it.  The runs of
    ``--confirm-with`` controllers are further starts.  ``max_iter``: IPOPT's limit for each of these
    solves (a warm start near a feasible point converges in a few hundred iterations; an infeasible
    verdict takes up to the solver's whole limit).
    """

    neighbours: bool = True
    max_iter: int = 500

    def __post_init__(self) -> None:
        require(self.max_iter >= 1, "confirm.max_iter", f"must be at least 1, got {self.max_iter}")


@dataclass(frozen=True)
class SavableConfig:
    """Body of ``configs/paper/savable.yaml``."""

    grid: GridConfig = field(default_factory=GridConfig)
    duration_s: float = 5.0
    plant: PlantOptions = field(default_factory=PlantOptions)
    thresholds: MetricThresholds = field(default_factory=MetricThresholds)
    torque_limit_nm: float = actuators.PEAK_TORQUE_NM
    #: the knee's and hip's speed bound (the actuators' 480 deg/s, where the rig faults); null: none
    speed_limit_deg_s: float | None = actuators.SPEED_LIMIT_DEG_PER_S
    collocation: CollocationConfig = field(default_factory=CollocationConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    replay: ReplayConfig = field(default_factory=ReplayConfig)
    chunk_cells: int = 13
    confirm: ConfirmConfig = field(default_factory=ConfirmConfig)

    @property
    def scenario(self) -> Scenario:
        """The horizon at the replay's step, the plant and the thresholds of every cell's verdict."""
        return Scenario(self.duration_s, self.replay.dt_s, self.plant, self.thresholds, "replay.dt_s")

    def __post_init__(self) -> None:
        positive(self.duration_s, "duration_s")
        positive(self.torque_limit_nm, "torque_limit_nm")
        if self.speed_limit_deg_s is not None:
            positive(self.speed_limit_deg_s, "speed_limit_deg_s")
        self.scenario.check(whole=False)  # the collocation's mesh, not the replay's steps, ends at the horizon
        require(self.chunk_cells >= 1, "chunk_cells", f"must be at least 1, got {self.chunk_cells}")
        if self.plant.torque_limit_nm is not None:
            raise FieldError("plant.torque_limit_nm", "must be null here: the limit is torque_limit_nm, a constraint")
        band = math.radians(self.thresholds.settle_band_deg)
        if band <= 10 * self.solver.constraint_tol:
            raise FieldError(
                "thresholds.settle_band_deg",
                f"{self.thresholds.settle_band_deg:g} deg is not reachable: it must exceed ten times "
                f"solver.constraint_tol ({self.solver.constraint_tol:g} rad)",
            )
        self.collocation.mesh(self.duration_s)  # a mesh that does not fit the horizon fails here

    @property
    def mesh(self) -> Array:
        """The collocation's interval boundaries, s."""
        return self.collocation.mesh(self.duration_s)

    @property
    def replay_steps(self) -> Array:
        """Fine steps of each interval in the replay: at least one, none longer than ``replay.dt_s``."""
        return np.maximum(1, np.ceil(np.diff(self.mesh) / self.replay.dt_s - 1e-9)).astype(int)
