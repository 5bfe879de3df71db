r"""How a controller holds up when the plant is not the model: one sweep per criterion, a score each.

The discipline is the double-pendulum community's robustness benchmark (dfki-ric-underactuated-lab
double_pendulum, the RealAIGym leaderboards): one sweep per criterion, each criterion scored as a share
of successes, and the mean over criteria as the overall score.  Beyond it, criterion 2 draws whole
models from the uncertainty that identification reports.

A **task** is one run of the crouch-to-stand of Sect. 4.1 (or of every cell of a grid) under one
perturbation.  It **succeeds** when its run is viable -- no knee hyperextension, the ZMP inside the
support region, not destabilised -- and it ends within the settling band of the thresholds (the
final-error band).  The controller always uses the nominal model; only the plant is perturbed.

=====================  ===========================================================  =================
criterion              sweep                                                        score
=====================  ===========================================================  =================
``model``              each Table 6 and Table 3 parameter alone: inertial and foot  share of tasks
                       parameters scaled over ``scale``, friction and bias moved
                       additively over their ranges, ``levels`` levels each
``identified``         ``draws`` models from N(mean, covariance) of identification  share of draws
``sensor_noise``       Gaussian noise on the angles and speeds the controller sees  share of levels
``torque_noise``       Gaussian noise on the applied torques                        whose repetitions
                                                                                    succeed > half
``lag``                actuators ``u <- u + k (u_cmd - u)`` per step, k over levels share of levels
``delay``              the controller sees the state 0 .. ``max_ms`` ago            share of levels
``pushes``             torque pulses at random times, amplitudes, widths, joints    share of runs
``saturation``         the actuators saturate at the limit (17.2 Nm)                share of tasks
=====================  ===========================================================  =================

The perturbations are applied inside the compiled engine (:func:`orthosis_cli.sim.kernel.perturbation`),
so a push or a delay runs at the engine's speed.  Every random draw comes from the seed through
:class:`numpy.random.SeedSequence` (model draws, push schedules) or the kernel's counter-based hash
(noise), so a result is the same for a seed whatever runs it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.config import FieldError, non_negative, positive, require, within
from orthosis_cli.control.controllers import Controller
from orthosis_cli.errors import ConfigError
from orthosis_cli.model import Model, actuators
from orthosis_cli.model.plant import Plant, PlantOptions
from orthosis_cli.model.uncertainty import (  # noqa: F401  (this module's readers find them here too)
    BIAS,
    FOOT,
    INERTIAL,
    PARAMETER_NAMES,
    Uncertainty,
    draw_models,
    model_parameters,
    physical,
    relative_uncertainty,
)
from orthosis_cli.sim import batch, kernel, verdict
from orthosis_cli.sim.metrics import MetricThresholds
from orthosis_cli.sim.scenario import Scenario
from orthosis_cli.sim.simulate import CROUCHED_HIP_DEG, CROUCHED_KNEE_DEG
from orthosis_cli.sim.viability import EngineConfig, GridConfig, initial_states

Array = NDArray[Any]

CRITERIA = ("model", "identified", "sensor_noise", "torque_noise", "lag", "delay", "pushes", "saturation")
#: cell rows per task on the executor (fixed, so that results do not depend on the worker count)
ROWS_PER_TASK = 512


def _range(v: tuple[float, float], name: str) -> None:
    lo, hi = v
    require(
        math.isfinite(lo) and math.isfinite(hi) and lo <= hi,
        name,
        f"expected [low, high] with low <= high, got {[lo, hi]}",
    )


@dataclass(frozen=True)
class ModelCriterion:
    """Criterion 1: each parameter alone; inertial and foot parameters scaled, friction and bias moved by."""

    enabled: bool = True
    levels: int = 21
    scale: tuple[float, float] = (0.75, 1.25)
    ankle_damping_delta_nm_s_per_rad: tuple[float, float] = (-0.01, 0.05)
    viscous_delta_nm_s_per_rad: tuple[float, float] = (-0.2, 0.6)
    coulomb_delta_nm: tuple[float, float] = (-0.5, 1.5)
    bias_delta_nm: tuple[float, float] = (-0.5, 0.5)

    def __post_init__(self) -> None:
        require(self.levels >= 1, "levels", f"must be at least 1, got {self.levels}")
        _range(self.scale, "scale")
        require(self.scale[0] > 0, "scale", f"must be positive factors, got {list(self.scale)}")
        for name in ("ankle_damping_delta_nm_s_per_rad", "viscous_delta_nm_s_per_rad", "coulomb_delta_nm"):
            _range(getattr(self, name), name)
        _range(self.bias_delta_nm, "bias_delta_nm")


@dataclass(frozen=True)
class IdentifiedCriterion:
    """Criterion 2: models drawn from the identified uncertainty (``relative_std`` when only a model is given)."""

    enabled: bool = True
    draws: int = 200
    relative_std: float = 0.05

    def __post_init__(self) -> None:
        require(self.draws >= 1, "draws", f"must be at least 1, got {self.draws}")
        # a standard error of 100% already draws negative masses: a model, not a plant (1e308: exit 2 unnamed)
        within(self.relative_std, "relative_std", 0.0, 1.0, "")


@dataclass(frozen=True)
class NoiseCriterion:
    """Criteria 3 and 4: ``levels`` noise levels from 0 to the maxima, ``repetitions`` runs each."""

    enabled: bool = True
    levels: int = 21
    repetitions: int = 10
    max_angle_deg: float = 1.0
    max_speed_deg_s: float = 20.0
    max_torque_nm: float = 5.0

    def __post_init__(self) -> None:
        require(self.levels >= 1, "levels", f"must be at least 1, got {self.levels}")
        require(self.repetitions >= 1, "repetitions", f"must be at least 1, got {self.repetitions}")
        for name in ("max_angle_deg", "max_speed_deg_s", "max_torque_nm"):
            non_negative(getattr(self, name), name)


@dataclass(frozen=True)
class LagCriterion:
    """Criterion 5: the actuators' lag k over ``levels`` from 1 (none) to ``k_min``."""

    enabled: bool = True
    levels: int = 21
    k_min: float = 0.02

    def __post_init__(self) -> None:
        require(self.levels >= 1, "levels", f"must be at least 1, got {self.levels}")
        require(0 < self.k_min <= 1, "k_min", f"must be in (0, 1], got {self.k_min}")


@dataclass(frozen=True)
class DelayCriterion:
    """Criterion 6: the controller's view delayed by 0 .. ``max_ms`` over ``levels``."""

    enabled: bool = True
    levels: int = 21
    max_ms: float = 40.0

    def __post_init__(self) -> None:
        require(self.levels >= 1, "levels", f"must be at least 1, got {self.levels}")
        non_negative(self.max_ms, "max_ms")


@dataclass(frozen=True)
class PushCriterion:
    """Criterion 7: ``runs`` torque pulses, each at a random time, amplitude, width and joint."""

    enabled: bool = True
    runs: int = 50
    joints: tuple[str, ...] = ("knee", "hip")
    amplitude_nm: tuple[float, float] = (2.0, 10.0)
    width_s: tuple[float, float] = (0.02, 0.2)
    time_s: tuple[float, float] = (0.2, 3.0)

    def __post_init__(self) -> None:
        require(self.runs >= 1, "runs", f"must be at least 1, got {self.runs}")
        require(len(self.joints) >= 1, "joints", "needs at least one joint")
        for j in self.joints:
            require(j in ("ankle", "knee", "hip"), "joints", f"expected ankle, knee or hip, got {j!r}")
        for name in ("amplitude_nm", "width_s", "time_s"):
            _range(getattr(self, name), name)
            require(getattr(self, name)[0] >= 0, name, f"must be >= 0, got {list(getattr(self, name))}")


@dataclass(frozen=True)
class SaturationCriterion:
    """Criterion 8: the actuators saturate at ``torque_limit_nm``."""

    enabled: bool = True
    torque_limit_nm: float = actuators.PEAK_TORQUE_NM

    def __post_init__(self) -> None:
        positive(self.torque_limit_nm, "torque_limit_nm")


@dataclass(frozen=True)
class CriteriaConfig:
    """The eight criteria (see the module docstring)."""

    model: ModelCriterion = field(default_factory=ModelCriterion)
    identified: IdentifiedCriterion = field(default_factory=IdentifiedCriterion)
    sensor_noise: NoiseCriterion = field(default_factory=NoiseCriterion)
    torque_noise: NoiseCriterion = field(default_factory=NoiseCriterion)
    lag: LagCriterion = field(default_factory=LagCriterion)
    delay: DelayCriterion = field(default_factory=DelayCriterion)
    pushes: PushCriterion = field(default_factory=PushCriterion)
    saturation: SaturationCriterion = field(default_factory=SaturationCriterion)


@dataclass(frozen=True)
class MapConfig:
    """The robust viability map: P(viable) per cell of ``grid`` over the draws of criterion 2."""

    enabled: bool = False
    grid: GridConfig = field(default_factory=GridConfig)
    draws: int = 200

    def __post_init__(self) -> None:
        require(self.draws >= 1, "draws", f"must be at least 1, got {self.draws}")


@dataclass(frozen=True)
class RobustnessConfig:
    """The config of ``orthosis robustness``."""

    cells: str = "crouch"
    knee_deg: float = CROUCHED_KNEE_DEG
    hip_deg: float = CROUCHED_HIP_DEG
    grid: GridConfig = field(default_factory=GridConfig)
    duration_s: float = 5.0
    plant: PlantOptions = field(default_factory=PlantOptions)
    thresholds: MetricThresholds = field(default_factory=MetricThresholds)
    engine: EngineConfig = field(default_factory=EngineConfig)
    criteria: CriteriaConfig = field(default_factory=CriteriaConfig)
    only: tuple[str, ...] = ()
    map: MapConfig = field(default_factory=MapConfig)
    chunk_rows: int = ROWS_PER_TASK

    def __post_init__(self) -> None:
        require(self.cells in ("crouch", "grid"), "cells", f"expected crouch or grid, got {self.cells!r}")
        for name in ("knee_deg", "hip_deg"):
            value = getattr(self, name)
            require(
                math.isfinite(value) and abs(value) <= 360.0, name, f"must be within [-360, 360] deg, got {value!r}"
            )
        sc = Scenario(self.duration_s, self.engine.dt_s, self.plant, self.thresholds)
        sc.check()
        cells = self.grid.n_cells if self.cells == "grid" else 1
        sc.work(cells * self.runs_per_cell(), "criteria", f"{cells} cells x {self.runs_per_cell()} runs")
        if self.map.enabled:
            m = self.map.grid.n_cells * self.map.draws
            sc.work(m, "map", f"{self.map.grid.n_cells} cells x {self.map.draws} draws")
        for name in self.only:
            require(name in CRITERIA, "only", f"expected criteria among {', '.join(CRITERIA)}, got {name!r}")
        require(self.chunk_rows >= 1, "chunk_rows", f"must be at least 1, got {self.chunk_rows}")
        delay = self.criteria.delay
        if delay.enabled and round(delay.max_ms * 1e-3 / self.engine.dt_s) > kernel.MAX_DELAY_STEPS:
            raise FieldError(
                "criteria.delay.max_ms",
                f"at most {kernel.MAX_DELAY_STEPS * self.engine.dt_s * 1e3:g} ms at engine.dt_s={self.engine.dt_s:g}",
            )

    @property
    def scenario(self) -> Scenario:
        """The horizon, step, plant and thresholds of every run."""
        return Scenario(self.duration_s, self.engine.dt_s, self.plant, self.thresholds)

    @property
    def n_steps(self) -> int:
        """The horizon in steps."""
        return self.scenario.n_steps

    def runs_per_cell(self) -> int:
        """Trajectories per cell over every enabled criterion (an estimate for the resource guard)."""
        c = self.criteria
        runs = {
            "model": c.model.levels * 20,
            "identified": c.identified.draws,
            "sensor_noise": c.sensor_noise.levels * c.sensor_noise.repetitions,
            "torque_noise": c.torque_noise.levels * c.torque_noise.repetitions,
            "lag": c.lag.levels,
            "delay": c.delay.levels,
            "pushes": c.pushes.runs,
            "saturation": 1,
        }
        return max(1, sum(runs[name] for name in self.active()))

    def active(self) -> list[str]:
        """The criteria that run: ``only`` (when given) among the enabled ones, in table order."""
        return [c for c in CRITERIA if getattr(self.criteria, c).enabled and (not self.only or c in self.only)]


def pack_variant(nominal: Array, values: Array) -> Array:
    """The packed nominal plant with its 20 parameters replaced (the foot's mounting offset theta* kept).

    Parameters
    ----------
    nominal : ndarray
        :func:`orthosis_cli.sim.kernel.pack_plant` of the nominal plant.
    values : ndarray
        The 20 parameters (:data:`PARAMETER_NAMES`).
    """
    L = kernel.LAYOUT
    p = nominal.copy()
    p[L["P_PHI"] : L["P_PHI"] + 6] = values[0:6]
    p[L["P_FR"] : L["P_FR"] + 8] = values[6:14]
    p[L["P_ANKLE"] : L["P_ANKLE"] + 6] = values[14:20]
    return p


@dataclass(frozen=True)
class Task:
    """One perturbed run: its criterion, level and repetition, and its plant and perturbation vectors."""

    criterion: str
    level: int
    repetition: int
    value: float
    plant: Array
    perturbation: Array
    label: str = ""


def _levels(lo: float, hi: float, n: int) -> Array:
    return np.array([lo]) if n == 1 else np.linspace(lo, hi, n)


def _seed(seed: int, *key: int) -> int:
    return int(np.random.SeedSequence([seed, *key]).generate_state(1, np.uint64)[0] >> np.uint64(12))


def build_tasks(model: Model, cfg: RobustnessConfig, seed: int, unc: Uncertainty | None = None) -> list[Task]:
    """Every task of every active criterion, in a fixed order.

    Parameters
    ----------
    model : Model
        The nominal model.
    cfg : RobustnessConfig
        The criteria.
    seed : int
        The root seed.
    unc : Uncertainty, optional
        Criterion 2's distribution (default: :func:`relative_uncertainty`).
    """
    nominal = kernel.pack_plant(Plant(model, cfg.plant))
    base = model_parameters(model)
    none = kernel.NO_PERTURBATION
    dt = cfg.engine.dt_s
    tasks: list[Task] = []
    cr = cfg.criteria
    active = cfg.active()
    if "model" in active:
        m = cr.model
        for i, name in enumerate(PARAMETER_NAMES):
            if i in INERTIAL or i in FOOT:
                vals = base[i] * _levels(*m.scale, m.levels)
            else:
                lo, hi = (
                    m.bias_delta_nm
                    if i in BIAS
                    else m.ankle_damping_delta_nm_s_per_rad
                    if i in (6, 7)
                    else m.viscous_delta_nm_s_per_rad
                    if i in (8, 9)
                    else m.coulomb_delta_nm
                )
                vals = base[i] + _levels(lo, hi, m.levels)
                if i not in BIAS:
                    vals = np.maximum(vals, 0.0)
            for lv, v in enumerate(vals):
                p = base.copy()
                p[i] = v
                tasks.append(Task("model", i * m.levels + lv, 0, float(v), pack_variant(nominal, p), none, name))
    if "identified" in active:
        u = unc if unc is not None else relative_uncertainty(model, cr.identified.relative_std)
        for k, v in enumerate(draw_models(u, cr.identified.draws, seed, model)):
            tasks.append(Task("identified", k, 0, float(k), pack_variant(nominal, v), none, "draw"))
    for crit, unit in (("sensor_noise", 1.0), ("torque_noise", 1.0)):
        if crit not in active:
            continue
        c = getattr(cr, crit)
        for lv, frac in enumerate(_levels(0.0, 1.0, c.levels)):
            for rep in range(c.repetitions):
                s = _seed(seed, CRITERIA.index(crit), lv, rep)
                if crit == "sensor_noise":
                    r = kernel.perturbation(
                        seed=s,
                        noise_q_rad=math.radians(frac * c.max_angle_deg),
                        noise_qd_rad_s=math.radians(frac * c.max_speed_deg_s),
                    )
                    val = frac * c.max_angle_deg
                else:
                    r = kernel.perturbation(seed=s, noise_u_nm=frac * c.max_torque_nm * unit)
                    val = frac * c.max_torque_nm
                tasks.append(Task(crit, lv, rep, float(val), nominal, r, "std"))
    if "lag" in active:
        for lv, k in enumerate(_levels(1.0, cr.lag.k_min, cr.lag.levels)):
            tasks.append(Task("lag", lv, 0, float(k), nominal, kernel.perturbation(lag=float(k)), "k"))
    if "delay" in active:
        for lv, ms in enumerate(_levels(0.0, cr.delay.max_ms, cr.delay.levels)):
            steps = round(ms * 1e-3 / dt)
            tasks.append(Task("delay", lv, 0, steps * dt * 1e3, nominal, kernel.perturbation(delay_steps=steps), "ms"))
    if "pushes" in active:
        pc = cr.pushes
        rng = np.random.default_rng(np.random.SeedSequence([seed, 7]))
        joints = {"ankle": 0, "knee": 1, "hip": 2}
        for k in range(pc.runs):
            j = joints[pc.joints[int(rng.integers(len(pc.joints)))]]
            amp = float(rng.uniform(*pc.amplitude_nm)) * (1.0 if rng.random() < 0.5 else -1.0)
            width = float(rng.uniform(*pc.width_s))
            t0 = float(rng.uniform(*pc.time_s))
            r = kernel.perturbation(pushes=((j, t0, width, amp),))
            tasks.append(Task("pushes", k, 0, amp, nominal, r, f"joint {j}, {t0:.3f} s, {width:.3f} s"))
    if "saturation" in active:
        sat = kernel.pack_plant(Plant(model, _limited(cfg.plant, cr.saturation.torque_limit_nm)))
        tasks.append(Task("saturation", 0, 0, cr.saturation.torque_limit_nm, sat, none, "Nm"))
    return tasks


def _limited(opts: PlantOptions, limit: float) -> PlantOptions:
    from dataclasses import replace

    return replace(opts, torque_limit_nm=limit)


def task_cells(model: Model, cfg: RobustnessConfig) -> Array:
    """The initial states every task runs from: the crouch, or the balanced cells of the grid.

    Parameters
    ----------
    model : Model
        The model (Eq. 21).
    cfg : RobustnessConfig
        ``cells`` and where.
    """
    if cfg.cells == "crouch":
        X0 = initial_states(model, np.array([cfg.knee_deg]), np.array([cfg.hip_deg]))
        if np.isnan(X0[0, 0]):
            raise ConfigError(f"knee {cfg.knee_deg:g}, hip {cfg.hip_deg:g} deg: no balanced ankle angle (Eq. 21)")
        return X0
    k, h = cfg.grid.axes()
    K, H = np.meshgrid(k, h)
    X0 = initial_states(model, K.ravel(), H.ravel())
    X0 = X0[~np.isnan(X0[:, 0])]
    if X0.shape[0] == 0:
        raise ConfigError("grid: no cell has a balanced initial condition (Eq. 21)")
    return X0


def settings_of(cfg: RobustnessConfig, stop_at_failure: bool = False) -> Array:
    """The engine's settings: full runs (no early stop: perturbed runs are not at rest when they look it).

    A run's success needs no step after its first failure, so ``stop_at_failure`` changes no score;
    it spares a sampled law's seconds of solves (its stored rows then end at that failure).

    Parameters
    ----------
    cfg : RobustnessConfig
        Horizon and thresholds.
    stop_at_failure : bool
        Stop a run at its first failure.
    """
    return cfg.scenario.settings(stop_at_failure=stop_at_failure)


def success(raw: Array, cfg: RobustnessConfig) -> Array:
    """Whether each run succeeded: viable and ending within the settling band.

    Parameters
    ----------
    raw : ndarray
        Kernel result rows (the kernel counted the samples outside the support region).
    cfg : RobustnessConfig
        The thresholds.
    """
    return verdict.judge(raw, verdict.Limits.of(cfg.thresholds)).success


@dataclass(frozen=True)
class Rows:
    """Runs to compute: row ``i`` starts at ``X0[i]`` on plant ``P[pi[i]]`` under perturbation ``R[ri[i]]``."""

    X0: Array
    P: Array
    R: Array
    pi: Array
    ri: Array

    @property
    def n(self) -> int:
        """The number of rows."""
        return int(self.X0.shape[0])

    @classmethod
    def of(cls, tasks: Sequence[Task], X0: Array) -> Rows:
        """Every task from every cell of X0, task-major.

        Parameters
        ----------
        tasks : sequence of Task
            The tasks.
        X0 : ndarray
            The cells (n_cells, 6).
        """
        nt, nx = len(tasks), X0.shape[0]
        ti, xi = np.divmod(np.arange(nt * nx), nx)
        P = np.array([t.plant for t in tasks]).reshape(-1, kernel.N_PLANT)
        R = np.array([t.perturbation for t in tasks]).reshape(-1, kernel.N_PERT)
        return cls(X0[xi], P, R, ti.astype(np.int64), ti.astype(np.int64))

    def then(self, other: Rows) -> Rows:
        """These rows followed by ``other``'s.

        Parameters
        ----------
        other : Rows
            More rows.
        """
        return Rows(
            np.concatenate([self.X0, other.X0]),
            np.concatenate([self.P, other.P]),
            np.concatenate([self.R, other.R]),
            np.concatenate([self.pi, other.pi + self.P.shape[0]]),
            np.concatenate([self.ri, other.ri + self.R.shape[0]]),
        )


def n_chunks(rows: Rows, chunk_rows: int) -> int:
    """The number of chunks ``rows`` are cut into.

    Parameters
    ----------
    rows : Rows
        The rows.
    chunk_rows : int
        Rows per chunk.
    """
    return batch.n_tasks(rows.n, chunk_rows)


def run_chunks(
    rows: Rows,
    controller: Array,
    settings: Array,
    chunk_rows: int = ROWS_PER_TASK,
    executor: Any = None,
    chunks: Sequence[int] | None = None,
    ci: Array | None = None,
    law: Any = None,
) -> dict[int, Array]:
    """Kernel result rows, chunk by chunk: ``{chunk: rows}`` for the chunks asked for (default: all).

    Parameters
    ----------
    rows : Rows
        The runs.
    controller : ndarray
        The packed controller (N,), or rows (n_c, N) that ``ci`` indexes per run
        (:func:`orthosis_cli.sim.kernel.pack_for_starts`).
    settings : ndarray
        The engine's settings.
    chunk_rows : int
        Rows per chunk (fixed, so that results do not depend on the executor).
    executor : Executor, optional
        Where the chunks run.
    chunks : sequence of int, optional
        Only these chunks (a shard).
    ci : ndarray, optional
        Each run's controller row (with 2-d ``controller``).
    law : Controller, optional
        A sampled law (the MPC), run period by period instead of ``controller`` (then empty).
    """
    tasks = chunk_tasks(rows, controller, settings, chunk_rows, chunks, ci, law)
    return {t.index: out for t, out in zip(tasks, batch.run(tasks, executor), strict=True)}


def chunk_tasks(
    rows: Rows,
    controller: Array,
    settings: Array,
    chunk_rows: int = ROWS_PER_TASK,
    chunks: Sequence[int] | None = None,
    ci: Array | None = None,
    law: Any = None,
) -> list[batch.RowsTask]:
    """The batch tasks of the chunks asked for (default: all), each with its chunk's index.

    Parameters
    ----------
    rows : Rows
        The runs.
    controller : ndarray
        The packed controller (N,) or rows (n_c, N); empty for a sampled ``law``.
    settings : ndarray
        The engine's settings.
    chunk_rows : int
        Rows per chunk.
    chunks : sequence of int, optional
        Only these chunks.
    ci : ndarray, optional
        Each run's controller row.
    law : Controller, optional
        A sampled law.
    """
    cuts = batch.cut(rows.n, chunk_rows, chunks)
    C = controller[None, :] if controller.ndim == 1 else controller
    ci = np.zeros(rows.n, dtype=np.int64) if ci is None else ci
    return [batch.RowsTask.of(c, sl, rows.X0, rows.P, C, rows.R, rows.pi, ci, rows.ri, settings, law) for c, sl in cuts]


@dataclass
class CriterionScore:
    """One criterion: its levels, each level's share of successful runs, and its score."""

    name: str
    values: Array
    labels: list[str]
    level_success: Array
    score: float
    runs: int

    def summary(self) -> dict[str, Any]:
        """Score, levels and outcomes, for ``--json``."""
        return {
            "score": self.score,
            "runs": self.runs,
            "levels": self.values.tolist(),
            "success": self.level_success.tolist(),
        }


def score_criteria(tasks: Sequence[Task], task_success: Array, active: Sequence[str]) -> dict[str, CriterionScore]:
    """Each criterion's score from its tasks' success (a share of cells per task).

    Noise criteria score the share of levels whose repetitions succeed more than half the time; the
    others, the share of successful tasks.

    Parameters
    ----------
    tasks : sequence of Task
        The tasks, in :func:`build_tasks` order.
    task_success : ndarray
        Each task's share of successful cells (1 or 0 for the crouch alone).
    active : sequence of str
        The criteria that ran.
    """
    out: dict[str, CriterionScore] = {}
    for crit in active:
        idx = [i for i, t in enumerate(tasks) if t.criterion == crit]
        if not idx:
            continue
        levels = sorted({tasks[i].level for i in idx})
        values, labels, per_level = [], [], []
        for lv in levels:
            mine = [i for i in idx if tasks[i].level == lv]
            values.append(tasks[mine[0]].value)
            labels.append(tasks[mine[0]].label)
            per_level.append(float(np.mean(task_success[mine])))
        ls = np.array(per_level)
        if crit in ("sensor_noise", "torque_noise"):
            score = float(np.mean(ls > 0.5))
        else:
            score = float(np.mean(task_success[idx]))
        out[crit] = CriterionScore(crit, np.array(values), labels, ls, score, len(idx))
    return out


def overall(scores: dict[str, CriterionScore]) -> float:
    """The mean of the criteria's scores (NaN when none ran).

    Parameters
    ----------
    scores : dict
        Per criterion.
    """
    return float(np.mean([s.score for s in scores.values()])) if scores else math.nan


def expected_viable_fraction(
    model: Model,
    controller: Controller,
    cfg: RobustnessConfig,
    draws: int,
    seed: int = 0,
    unc: Uncertainty | None = None,
    executor: Any = None,
) -> float:
    """The expected share of the grid's cells that succeed over ``draws`` models of criterion 2.

    The robustness evaluation a design objective can call.

    Parameters
    ----------
    model : Model
        The nominal model (the controller's).
    controller : Controller
        The controller.
    cfg : RobustnessConfig
        Grid, horizon, thresholds and criterion 2's spread.
    draws : int
        Model draws.
    seed : int
        The draws' seed.
    unc : Uncertainty, optional
        The distribution (default: relative).
    executor : Executor, optional
        Where the runs go.
    """
    from dataclasses import replace

    grid_cfg = replace(cfg, cells="grid", only=("identified",))
    grid_cfg = replace(
        grid_cfg, criteria=replace(cfg.criteria, identified=replace(cfg.criteria.identified, draws=draws))
    )
    tasks = build_tasks(model, grid_cfg, seed, unc)
    X0 = task_cells(model, grid_cfg)
    rows = Rows.of(tasks, X0)
    C, ci = kernel.pack_for_starts(controller, rows.X0)
    out = run_chunks(rows, C, settings_of(grid_cfg), cfg.chunk_rows, executor, ci=ci)
    raw = np.concatenate([out[c] for c in sorted(out)])
    return float(np.mean(success(raw, grid_cfg)))
