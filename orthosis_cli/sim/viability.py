r"""Region of viability (Sect. 4.2): a grid of balanced initial conditions, each simulated and classified.

Every cell starts at rest from knee and hip angles on a grid, with the ankle
solved for balance (Eq. 21), and is simulated with the compiled closed loop of
:func:`orthosis_cli.sim.kernel.run_cells` and judged by :func:`orthosis_cli.sim.verdict.judge`
(the outcome codes are :class:`~orthosis_cli.sim.verdict.Outcome`: viable, knee_hyperextension,
zmp_exit, both, destabilised, no_balanced_ic).

The grid is cut into chunks of ``chunk_cells`` cells (row-major over hip, then
knee); :func:`run_chunk` classifies one.  Running a whole map into a file --
chunks streamed to ``OUT.partial.h5``, resume, shards and merge -- is
:mod:`orthosis_cli.sim.viability_store`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli import limits
from orthosis_cli.config import FieldError, positive, require
from orthosis_cli.control.controllers import Controller
from orthosis_cli.errors import ConfigError
from orthosis_cli.model import Model
from orthosis_cli.model.plant import Plant, PlantOptions
from orthosis_cli.sim import batch, integrate, kernel, sampled, verdict
from orthosis_cli.sim.metrics import MetricThresholds, compute
from orthosis_cli.sim.scenario import Scenario

Array = NDArray[Any]

# the outcome codes, defined in verdict.py; named here too for the map's readers
OUTCOME_NAMES = verdict.OUTCOME_NAMES
VIABLE, HYPER, ZMP_EXIT, BOTH, DESTABILISED, NO_IC, OVER_SPEED = (int(c) for c in verdict.Outcome)
NOT_DONE = verdict.NOT_DONE
#: per-cell datasets besides /outcome
CELL_DATASETS = ("peak_torque_nm", "settling_time_s", "ankle_deg", "zmp_min_m", "zmp_max_m", "peak_speed_deg_s")


@dataclass(frozen=True)
class GridConfig:
    """Knee (x axis) and hip (y axis) ranges in degrees relative to upright, inclusive, and point counts."""

    knee_deg: tuple[float, float] = (-30.0, 0.0)
    hip_deg: tuple[float, float] = (-20.0, 60.0)
    knee_points: int = 13
    hip_points: int = 33

    def __post_init__(self) -> None:
        for name in ("knee_deg", "hip_deg"):
            lo, hi = getattr(self, name)
            require(lo <= hi, name, f"expected [low, high] with low <= high, got {[lo, hi]}")
        require(self.knee_points >= 1, "knee_points", f"must be at least 1, got {self.knee_points}")
        require(self.hip_points >= 1, "hip_points", f"must be at least 1, got {self.hip_points}")
        limits.guard("cells", self.n_cells, "knee_points", f"a grid of {self.knee_points} x {self.hip_points} points")

    @property
    def n_cells(self) -> int:
        """Cells of the grid: knee points x hip points."""
        return self.knee_points * self.hip_points

    def axes(self) -> tuple[Array, Array]:
        """(knee_deg, hip_deg) grid axes."""
        return np.linspace(*self.knee_deg, self.knee_points), np.linspace(*self.hip_deg, self.hip_points)


@dataclass(frozen=True)
class EngineConfig:
    """Fixed-step RK4 of the compiled loop; metrics sampled at every step.

    Early stopping (see :func:`~orthosis_cli.sim.kernel.run_cells`) ends a
    cell once it has destabilised or come to rest inside the settling band.
    """

    dt_s: float = 1e-3
    early_stop: bool = True
    rest_speed_deg_s: float = 0.05
    rest_margin_deg: float = 0.5
    rest_torque_margin_nm: float = 0.1

    def __post_init__(self) -> None:
        positive(self.dt_s, "dt_s")
        positive(self.rest_speed_deg_s, "rest_speed_deg_s")
        positive(self.rest_margin_deg, "rest_margin_deg")
        positive(self.rest_torque_margin_nm, "rest_torque_margin_nm")


@dataclass(frozen=True)
class JudgingConfig:
    """How a cell's failures are judged; the defaults judge every failure over the whole horizon.

    Each option is one hypothesis for the paper's "ZMP satisfied in every LQR cell" (Sect. 4.2;
    docs/zmp_hypotheses.md), none of them a default:

    ``stop_at_first_failure`` (a)
        a cell ends at its first failure, so a ZMP excursion after the knee has hyperextended is
        never judged;
    ``zmp_supported_mass_kg`` (c)
        the mass the feet carry in the ZMP (the model's ``assumptions.supported_mass_kg``), for
        example an 8-year-old's whole body;
    ``zmp_min_vertical_force_n`` (d)
        the ZMP is judged only while the ground's vertical reaction on the feet exceeds this (N):
        where the feet unload, the computed ZMP has no meaning.

    The knee's mechanical stop (b) is a plant option (``plant.knee_stop``), the grid and horizon
    (e) are ``grid`` and ``duration_s``.

    ``speed_limit_deg_s`` is the device's, not the paper's: a cell free of every other failure
    whose knee or hip ran faster than this (deg/s; the actuators' 480 deg/s, where the rig faults)
    is a failure, ``speed_limit``.  Null (the default): every map stores each cell's peak speed
    and judges none.
    """

    stop_at_first_failure: bool = False
    zmp_supported_mass_kg: float | None = None
    zmp_min_vertical_force_n: float | None = None
    speed_limit_deg_s: float | None = None

    def __post_init__(self) -> None:
        if self.speed_limit_deg_s is not None:
            positive(self.speed_limit_deg_s, "speed_limit_deg_s")
        if self.zmp_supported_mass_kg is not None:
            positive(self.zmp_supported_mass_kg, "zmp_supported_mass_kg")
        if self.zmp_min_vertical_force_n is not None and not math.isfinite(self.zmp_min_vertical_force_n):
            raise FieldError("zmp_min_vertical_force_n", "must be a finite number of newtons or null")


@dataclass(frozen=True)
class ViabilityConfig:
    """Body of ``configs/paper/viability.yaml``."""

    grid: GridConfig = field(default_factory=GridConfig)
    duration_s: float = 5.0
    plant: PlantOptions = field(default_factory=PlantOptions)
    thresholds: MetricThresholds = field(default_factory=MetricThresholds)
    engine: EngineConfig = field(default_factory=EngineConfig)
    chunk_cells: int = 64
    judging: JudgingConfig = field(default_factory=JudgingConfig)

    def __post_init__(self) -> None:
        sc = self.scenario
        sc.check()
        sc.work(self.grid.n_cells, "grid", f"{self.grid.n_cells} cells")
        require(self.chunk_cells >= 1, "chunk_cells", f"must be at least 1, got {self.chunk_cells}")

    @property
    def scenario(self) -> Scenario:
        """The horizon, step, plant and thresholds of every cell."""
        return Scenario(self.duration_s, self.engine.dt_s, self.plant, self.thresholds)

    @property
    def n_steps(self) -> int:
        """RK4 steps per cell: ``duration_s / engine.dt_s``."""
        return self.scenario.n_steps


# -- cells --------------------------------------------------------------------------------------


def initial_states(model: Model, knee_deg: Array, hip_deg: Array) -> Array:
    """Balanced initial states at rest for flat arrays of knee/hip angles, (n, 6); NaN rows: none.

    The ankle angle solves Eq. 21; where no admissible ankle angle exists, q1 is NaN.

    Parameters
    ----------
    model : Model
        The identified model.
    knee_deg, hip_deg : array_like
        Knee and hip angles of each cell, deg from upright, flat arrays of the same length.
    """
    knee = np.radians(np.asarray(knee_deg, dtype=float))
    hip = np.radians(np.asarray(hip_deg, dtype=float))
    q1 = model.balanced_ankle_or_nan(knee, hip)
    X = np.zeros((knee.size, 6))
    X[:, 0], X[:, 1], X[:, 2] = q1, knee, hip
    return X


def engine_settings(cfg: ViabilityConfig, *, stop_at_failure: bool = False) -> Array:
    """The settings vector of :func:`~orthosis_cli.sim.kernel.run_cells` for a viability config.

    Parameters
    ----------
    cfg : ViabilityConfig
        Horizon, thresholds and engine options.
    stop_at_failure : bool
        Stop each cell at its first failure (a design objective needs only the verdict).
    """
    e = cfg.engine
    return cfg.scenario.settings(
        early_stop=e.early_stop,
        rest_speed=math.radians(e.rest_speed_deg_s),
        rest_margin_rad=math.radians(e.rest_margin_deg),
        rest_torque_margin=e.rest_torque_margin_nm,
        stop_at_failure=stop_at_failure or cfg.judging.stop_at_first_failure,
        zmp_min_vertical_force_n=(
            -math.inf if cfg.judging.zmp_min_vertical_force_n is None else cfg.judging.zmp_min_vertical_force_n
        ),
    )


def classify(raw: Array, X0: Array, cfg: ViabilityConfig) -> dict[str, Array]:
    """Outcome codes and per-cell maps from :func:`run_cells` rows (NaN rows of X0: no balanced IC).

    A destabilised cell is ``destabilised`` whatever else happened, and has no settling time.

    Parameters
    ----------
    raw : ndarray
        Result rows of :func:`~orthosis_cli.sim.kernel.run_cells` (columns ``CELL_FIELDS``), one per
        row of ``X0`` with a balanced ankle, in order.
    X0 : ndarray
        Every cell's initial state, (n, 6); q1 NaN where there is no balanced ankle.
    cfg : ViabilityConfig
        The thresholds, the horizon and the step.
    """
    n = X0.shape[0]
    th = cfg.thresholds
    ok = ~np.isnan(X0[:, 0])
    outcome = np.full(n, NO_IC, dtype=np.int8)
    res: dict[str, Array] = {k: np.full(n, np.nan) for k in CELL_DATASETS}
    res["ankle_deg"] = np.degrees(X0[:, 0] - math.pi / 2)
    if raw.shape[0]:
        v = verdict.judge(raw, verdict.Limits.of(th, cfg.judging.speed_limit_deg_s))
        outcome[ok] = v.codes()
        res["peak_torque_nm"][ok] = v.peak_torque_nm
        res["peak_speed_deg_s"][ok] = v.peak_speed_deg_s
        settle_idx = verdict.column(raw, "last_outside_band") + 1
        res["settling_time_s"][ok] = np.where(
            (settle_idx <= cfg.n_steps) & ~v.destabilised, settle_idx * cfg.engine.dt_s, np.nan
        )
        res["zmp_min_m"][ok] = verdict.column(raw, "zmp_min_m")
        res["zmp_max_m"][ok] = verdict.column(raw, "zmp_max_m")
    res["outcome"] = outcome
    return res


@dataclass(frozen=True)
class ChunkTask:
    """One chunk of a map: its cells' initial states and the packed closed loop (picklable, for workers).

    ``controller`` is one packed law (N,) for every cell, or rows (n_c, N) with ``ci`` giving each
    cell's row (a law that picks per start: :func:`orthosis_cli.sim.kernel.pack_for_starts`).
    """

    index: int
    X0: Array
    plant: Array
    controller: Array
    settings: Array
    cfg: ViabilityConfig
    ci: Array | None = None
    #: a sampled law (the MPC), run period by period (:mod:`orthosis_cli.sim.sampled`); ``controller`` is empty
    law: Any = None

    @classmethod
    def of(
        cls, index: int, X0: Array, plant: Array, controller: Any, settings: Array, cfg: ViabilityConfig
    ) -> ChunkTask:
        """The task of cells ``X0`` under a law: packed once, or once per law it picks for these starts.

        Parameters
        ----------
        index : int
            The chunk.
        X0 : ndarray
            Its cells' initial states (NaN rows: no balanced start).
        plant : ndarray
            The packed plant.
        controller : Controller
            The law.
        settings : ndarray
            The engine's settings.
        cfg : ViabilityConfig
            The map's config.
        """
        if sampled.is_sampled(controller):
            return cls(index, X0, plant, np.zeros(0), settings, cfg, law=controller)
        C, ci = kernel.pack_for_starts(controller, X0)
        if C.shape[0] == 1:
            return cls(index, X0, plant, C[0], settings, cfg)
        return cls(index, X0, plant, C, settings, cfg, ci)


def run_chunk(task: ChunkTask) -> tuple[int, dict[str, Array]]:
    """Classify one chunk's cells: ``(chunk index, per-cell maps)``.

    Parameters
    ----------
    task : ChunkTask
        The chunk.
    """
    ok = ~np.isnan(task.X0[:, 0])
    X0 = task.X0[ok]
    n = X0.shape[0]
    if task.law is not None:
        raw = sampled.cells(task.law, task.plant, X0, task.settings)
        return task.index, classify(raw, task.X0, task.cfg)
    R, ri = batch.nominal(n)
    one = np.zeros(n, dtype=np.int64)
    C = task.controller[None, :] if task.ci is None else task.controller
    ci = one if task.ci is None else task.ci[ok]
    rows = batch.RowsTask.of(task.index, slice(0, n), X0, task.plant[None, :], C, R, one, ci, ri, task.settings)
    return task.index, classify(batch.run_rows(rows), task.X0, task.cfg)


def compute_cells(model: Model, controller: Controller, cfg: ViabilityConfig, knee_deg: Array, hip_deg: Array) -> Any:
    """Classify arbitrary cells in memory (flat knee/hip arrays, deg): the engine without files.

    Parameters
    ----------
    model : Model
        The plant model (and the controller's).
    controller : Controller
        The controller.
    cfg : ViabilityConfig
        Horizon, plant options, thresholds and engine options (its grid is not used).
    knee_deg, hip_deg : array_like
        Initial knee and hip angles of each cell, deg from upright.
    """
    X0 = initial_states(model, knee_deg, hip_deg)
    p = kernel.pack_plant(Plant(model, cfg.plant))
    return run_chunk(ChunkTask.of(0, X0, p, controller, engine_settings(cfg), cfg))[1]


def reference_cells(
    model: Model,
    controller: Controller,
    cfg: ViabilityConfig,
    knee_deg: Array,
    hip_deg: Array,
    *,
    method: str = "DOP853",
    rtol: float = 1e-10,
    atol: float = 1e-10,
    compiled_rhs: bool = True,
) -> dict[str, Array]:
    """Per-cell adaptive integration (scipy ``solve_ivp``) over the full horizon, no early stop.

    The trajectory is sampled at the engine's sample times, and the metrics are
    computed by :func:`orthosis_cli.sim.metrics.compute` on the numpy path's
    torques and ZMP.  ``compiled_rhs`` integrates the compiled right-hand side
    (pinned to ``Plant.accel`` + ``controller.torques``) for speed; otherwise the
    numpy path itself.

    Parameters
    ----------
    model : Model
        The plant model (and the controller's).
    controller : Controller
        The controller.
    cfg : ViabilityConfig
        Horizon, step (the sample interval), plant options and thresholds (its grid is not used).
    knee_deg, hip_deg : array_like
        Initial knee and hip angles of each cell, deg from upright.
    method : str
        The ``solve_ivp`` method.
    rtol, atol : float
        The ``solve_ivp`` relative and absolute tolerances.
    compiled_rhs : bool
        Integrate the compiled right-hand side rather than the numpy closed loop.
    """
    from scipy.integrate import solve_ivp

    X0 = initial_states(model, knee_deg, hip_deg)
    plant = Plant(model, cfg.plant)
    loop = integrate.ClosedLoop(plant, controller)
    p, c = kernel.pack(plant, controller)
    t = np.arange(cfg.n_steps + 1) * cfg.engine.dt_s
    a = model.params.assumptions
    rows = []

    def compiled(_t: float, x: Array) -> Array:
        return np.asarray(kernel.rhs_single(x, p, c, _t))

    f: Callable[[float, Array], Array] = compiled if compiled_rhs else loop.rhs
    if compiled_rhs and loop.n_states > 6:
        raise ConfigError("compiled_rhs: the compiled right-hand side has no integrator states")
    for x0 in X0[~np.isnan(X0[:, 0])]:
        xa = np.concatenate([x0, np.zeros(loop.n_states - 6)])  # the integrators start at zero
        sol = solve_ivp(f, (0.0, float(t[-1])), xa, method=method, t_eval=t, rtol=rtol, atol=atol)
        X = sol.y.T
        out = loop.outputs(X, t)
        m = compute(t, X[:, :3], out["u"][:, 1:], out["zmp"], (a.support_heel_m, a.support_toe_m), cfg.thresholds)
        dev = np.abs(X[:, :3] - np.array([math.pi / 2, 0.0, 0.0])).max(axis=-1)
        outside = np.nonzero(dev > math.radians(cfg.thresholds.settle_band_deg))[0]
        inside = (out["zmp"] >= a.support_heel_m) & (out["zmp"] <= a.support_toe_m)
        th = cfg.thresholds
        failed = np.nonzero(
            (X[:, 1] >= math.radians(th.hyperextension_deg)) | ~inside | (dev > math.radians(th.destabilised_deg))
        )[0]
        rows.append(
            [
                m["peak_torque_knee_nm"],
                m["peak_torque_hip_nm"],
                X[:, 1].max(),
                dev.max(),
                m["zmp_min_m"],
                m["zmp_max_m"],
                float(np.count_nonzero(~inside)),
                float(outside[-1]) if outside.size else -1.0,
                float(len(t)),
                float(cfg.n_steps),
                float(failed[0]) if failed.size else -1.0,
                float(dev[-1]),
                float(np.abs(X[-1, 3:]).max()),
                float(np.abs(X[:, 4:6]).max()),
            ]
        )
    raw = np.array(rows, dtype=float).reshape(-1, kernel.N_FIELDS)
    return classify(raw, X0, cfg)
