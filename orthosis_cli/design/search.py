r"""``orthosis synthesize --objective viability``: gains designed on the nonlinear, torque-limited plant.

Pole placement (:mod:`orthosis_cli.control.synthesis`) optimises the linearised loop; this design
optimises what a designer needs on the real plant: the share of crouched starts from which the
controller stands the child up without hyperextending the knee, without the ZMP leaving the feet, and
within the actuators' torque (:mod:`orthosis_cli.design.objective`).  CMA-ES
(:mod:`orthosis_cli.design.cmaes`) searches the parametrisation's box
(:mod:`orthosis_cli.design.parametrisation`) from a start: given gains (the paper's, a pole-placement
result) or a random point.

The torque limit (17.2 Nm, Sect. 2) is a **penalty** by default: the plant is not saturated, and a
cell whose peak torque exceeds the limit does not count (and its margin says by how much).  With
``torque_limit: saturation`` the plant saturates at the limit instead, as the actuators would.

After the search the designed gains are judged on the design grid and, to show over-fitting, on a
**held-out** grid of ``held_out.resolution`` times the resolution, offset by half its spacing.  A
**Pareto front** of viable fraction against torque comes from re-designing at each torque limit of
``pareto.torque_limits_nm``, each started from the main design.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from orthosis_cli import limits
from orthosis_cli.config import FieldError, positive, require, within
from orthosis_cli.control.controllers import ControllerSpec
from orthosis_cli.control.objective import ObjectiveConfig, check_gain_bounds, check_gain_limits
from orthosis_cli.design.cmaes import CMAConfig, Generation, minimise
from orthosis_cli.design.objective import (
    Criteria,
    Score,
    ScoreWeights,
    ViabilityObjective,
    judge_cells,
    run_candidates,
)
from orthosis_cli.design.parametrisation import Parametrisation, VariantConfig, make_parametrisation
from orthosis_cli.errors import ConfigError, InterruptedRunError, SynthesisError
from orthosis_cli.interrupts import deferred_interrupts
from orthosis_cli.model import Model, actuators
from orthosis_cli.model.plant import Plant, PlantOptions
from orthosis_cli.model.uncertainty import draw_models, relative_uncertainty
from orthosis_cli.sim import kernel, verdict
from orthosis_cli.sim.metrics import MetricThresholds
from orthosis_cli.sim.robustness import pack_variant
from orthosis_cli.sim.scenario import Scenario
from orthosis_cli.sim.simulate import CROUCHED_HIP_DEG, CROUCHED_KNEE_DEG
from orthosis_cli.sim.viability import (
    NO_IC,
    OUTCOME_NAMES,
    EngineConfig,
    GridConfig,
    ViabilityConfig,
    classify,
    engine_settings,
    initial_states,
)

Array = NDArray[Any]


@dataclass(frozen=True)
class StartConfig:
    """Where the search starts: ``controller`` (an artefact: gains, or a synthesis with LQR weights) or ``random``.

    ``controller`` is a path, relative to the config file (or given with ``--start``).
    """

    kind: Literal["controller", "random"] = "random"
    controller: str | None = None

    def __post_init__(self) -> None:
        if self.kind == "controller" and not self.controller:
            raise FieldError("controller", "a path is needed with kind: controller (or give --start)")


@dataclass(frozen=True)
class HeldOutConfig:
    """The finer grid the designed gains are judged on: ``resolution`` times finer, offset by half its spacing."""

    enabled: bool = True
    resolution: int = 2

    def __post_init__(self) -> None:
        require(self.resolution >= 2, "resolution", f"must be at least 2, got {self.resolution}")


@dataclass(frozen=True)
class ParetoConfig:
    """Re-design at each torque limit (from the main design) for the front of viable fraction against torque."""

    enabled: bool = True
    torque_limits_nm: tuple[float, ...] = (12.0, 14.5, 20.0)
    max_generations: int = 12

    def __post_init__(self) -> None:
        for v in self.torque_limits_nm:
            positive(v, "torque_limits_nm")
        require(self.max_generations >= 1, "max_generations", f"must be at least 1, got {self.max_generations}")


@dataclass(frozen=True)
class RobustDesignConfig:
    """Design for the expected counted fraction over ``draws`` models of robustness criterion 2.

    With ``draws`` > 0 every candidate runs on ``draws`` plants drawn from N(model, covariance) (the
    model's standard errors when it carries them, else ``relative_std`` of each parameter), instead of
    the nominal plant alone: the score's fraction is then the expected fraction over those models
    (:func:`orthosis_cli.sim.robustness.expected_viable_fraction`, pinned to it by a test).
    """

    draws: int = 0
    relative_std: float = 0.05
    seed: int = 0

    def __post_init__(self) -> None:
        require(self.draws >= 0, "draws", f"must be a non-negative integer, got {self.draws}")
        require(self.seed >= 0, "seed", f"must be a non-negative integer, got {self.seed}")
        positive(self.relative_std, "relative_std")
        # as the robustness run's criterion 2: a standard error of 100% already draws negative masses
        within(self.relative_std, "relative_std", 0.0, 1.0, "")


@dataclass(frozen=True)
class DesignConfig:
    """The config of ``orthosis synthesize --objective viability`` (``objective: viability`` in the file)."""

    objective: Literal["viability"] = "viability"
    grid: GridConfig = field(default_factory=GridConfig)
    include_crouch: bool = True
    crouch_knee_deg: float = CROUCHED_KNEE_DEG
    crouch_hip_deg: float = CROUCHED_HIP_DEG
    duration_s: float = 5.0
    plant: PlantOptions = field(default_factory=PlantOptions)
    thresholds: MetricThresholds = field(default_factory=MetricThresholds)
    engine: EngineConfig = field(default_factory=EngineConfig)
    torque_limit_nm: float = actuators.PEAK_TORQUE_NM
    torque_limit: Literal["penalty", "saturation"] = "penalty"
    require_settled: bool = True
    weights: ScoreWeights = field(default_factory=ScoreWeights)
    #: penalise gains whose linearised loop at upright is unstable: a horizon-limited score cannot see a slow
    #: divergence (measured: an unconstrained MBC design had counted 35% of the grid with an unstable upright)
    linear_stability: bool = True
    #: J of Eq. 18-19 for the report, and the linearised loop's stability check
    pole_placement: ObjectiveConfig = field(default_factory=ObjectiveConfig)
    friction_mode: Literal["viscous", "smoothed", "paper"] = "viscous"
    mbc_bounds: tuple[float, float] = (-100.0, 100.0)
    linear_p_limit_nm_per_rad: float = 100.0
    linear_d_limit_nm_s_per_rad: float = 10.0
    lqr_range: float = 3.0
    start: StartConfig = field(default_factory=StartConfig)
    cma: CMAConfig = field(default_factory=CMAConfig)
    held_out: HeldOutConfig = field(default_factory=HeldOutConfig)
    pareto: ParetoConfig = field(default_factory=ParetoConfig)
    robust: RobustDesignConfig = field(default_factory=RobustDesignConfig)
    #: the law's variants (integral action, the third condition, the foot in the momentum terms)
    variant: VariantConfig = field(default_factory=VariantConfig)

    def __post_init__(self) -> None:
        positive(self.torque_limit_nm, "torque_limit_nm")
        sc = Scenario(self.duration_s, self.engine.dt_s, self.plant, self.thresholds)
        sc.check()
        draws = max(1, self.robust.draws)
        sc.work(self.grid.n_cells * draws, "grid", f"one candidate's {self.grid.n_cells} cells x {draws} draws")
        per_candidate = self.grid.n_cells * draws * limits.steps(self.duration_s, self.engine.dt_s)
        pop = self.cma.largest_population()
        limits.guard(
            "candidates",
            pop,
            "cma.popsize",
            f"the last restart's population (popsize {self.cma.popsize} doubled {self.cma.restarts} times)",
        )
        evals = self.cma.evaluations_bound()
        if self.pareto.enabled:
            small = float(self.cma.popsize)
            per_limit = min(self.cma.max_evaluations + small, small * self.pareto.max_generations)
            evals += len(self.pareto.torque_limits_nm) * per_limit
        limits.guard(
            "work",
            evals * per_candidate,
            "cma",
            f"up to {evals:.3g} candidates (cma and pareto budgets) x {per_candidate:.3g} steps each",
        )
        lo, hi = self.mbc_bounds
        check_gain_bounds(lo, hi, "mbc_bounds")
        require(lo < hi, "mbc_bounds", f"lower bound must be below the upper bound, got [{lo:g}, {hi:g}]")
        check_gain_limits(
            self.linear_p_limit_nm_per_rad,
            self.linear_d_limit_nm_s_per_rad,
            "linear_p_limit_nm_per_rad",
            "linear_d_limit_nm_s_per_rad",
        )
        positive(self.lqr_range, "lqr_range")

    def viability(self, grid: GridConfig | None = None) -> ViabilityConfig:
        """The viability config the design judges cells by (the design grid, or ``grid``).

        Parameters
        ----------
        grid : GridConfig, optional
            Another grid (the held-out one).
        """
        return ViabilityConfig(
            grid=grid or self.grid,
            duration_s=self.duration_s,
            plant=self.design_plant,
            thresholds=self.thresholds,
            engine=self.engine,
        )

    @property
    def design_plant(self) -> PlantOptions:
        """The plant the cells run on: saturated at the torque limit in ``saturation`` mode."""
        if self.torque_limit == "saturation":
            return replace(self.plant, torque_limit_nm=self.torque_limit_nm)
        return self.plant


def design_plants(model: Model, cfg: DesignConfig) -> Array:
    """The packed plants every candidate runs on: the nominal one, or ``cfg.robust.draws`` draws of it.

    Parameters
    ----------
    model : Model
        The nominal model.
    cfg : DesignConfig
        The design (its plant options and ``robust``).
    """
    nominal = kernel.pack_plant(Plant(model, cfg.design_plant))
    if cfg.robust.draws == 0:
        return nominal[None, :]
    unc = relative_uncertainty(model, cfg.robust.relative_std)
    return np.stack([pack_variant(nominal, v) for v in draw_models(unc, cfg.robust.draws, cfg.robust.seed, model)])


def design_objective(
    model: Model, param: Parametrisation, cfg: DesignConfig, limit: float | None = None, executor: Any = None
) -> ViabilityObjective:
    """The score a design maximises: ``cfg``'s cells and plants, judged at the torque limit ``limit``.

    Parameters
    ----------
    model : Model
        The plant and the controller's model.
    param : Parametrisation
        What a decision vector means.
    cfg : DesignConfig, optional
        The design (default: the built-in one).
    limit : float, optional
        The torque limit (default: ``cfg.torque_limit_nm``; the Pareto front changes it).
    executor : Executor, optional
        Where candidates' cells run.
    """
    limit = cfg.torque_limit_nm if limit is None else limit
    X0, crouch = design_cells(model, cfg)
    vcfg = cfg.viability()
    fail = limit if cfg.torque_limit == "penalty" else math.inf
    return ViabilityObjective(
        model,
        param,
        X0,
        design_plants(model, cfg),
        replace_settings(engine_settings(vcfg, stop_at_failure=True), fail),
        criteria(cfg, vcfg.n_steps, model, limit),
        cfg.weights,
        crouch=crouch,
        stability=cfg.pole_placement,
        linear_stability=cfg.linear_stability,
        friction_mode=cfg.friction_mode,
        executor=executor,
        foot=cfg.plant.ankle_stiffness,
    )


def held_out_grid(g: GridConfig, resolution: int) -> GridConfig:
    """``resolution`` times finer than ``g``, offset by half its spacing: no point of ``g`` is on it.

    Parameters
    ----------
    g : GridConfig
        The design grid.
    resolution : int
        How many times finer.
    """

    def axis(lohi: tuple[float, float], n: int) -> tuple[tuple[float, float], int]:
        lo, hi = lohi
        if n <= 1 or hi == lo:
            return lohi, n
        d = (hi - lo) / (n - 1) / resolution
        return (lo + d / 2, hi - d / 2), resolution * (n - 1)

    (kd, kn), (hd, hn) = axis(g.knee_deg, g.knee_points), axis(g.hip_deg, g.hip_points)
    return GridConfig(knee_deg=kd, hip_deg=hd, knee_points=kn, hip_points=hn)


@dataclass
class MapJudgement:
    """The designed gains on a grid: outcome codes and what counts (torque and settling included)."""

    knee_deg: Array
    hip_deg: Array
    outcome: Array
    counts: Array
    peak_torque_nm: Array

    @property
    def fraction(self) -> float:
        """Share of the grid's cells that count."""
        return float(np.mean(self.counts)) if self.counts.size else 0.0

    @property
    def viable(self) -> Array:
        """Viable as ``orthosis viability`` classifies a cell (:data:`~orthosis_cli.sim.verdict.SUCCESS_OUTCOMES`)."""
        return verdict.accepts(self.outcome, verdict.SUCCESS_OUTCOMES)

    @property
    def viable_within_limit(self) -> Array:
        """Viable with the peak torque within the limit, per cell."""
        return self.viable & (self.peak_torque_nm <= self._limit)

    _limit: float = math.inf

    def outcome_counts(self) -> dict[str, int]:
        """How many cells ended in each outcome."""
        return {name: int(np.sum(self.outcome == code)) for code, name in enumerate(OUTCOME_NAMES)}

    def summary(self) -> dict[str, Any]:
        """Fractions and counts, for ``--json``; each fraction is of all ``cells`` of the grid.

        ``fraction_counted``: the cells that count (viable, within the torque limit and, with
        ``require_settled``, settled); ``fraction_viable_within_limit``: viable and within the limit;
        ``fraction_viable``: viable as ``orthosis viability`` classifies the cell, whatever its torque.
        """
        n = self.outcome.size
        return {
            "cells": int(n),
            "fraction_counted": self.fraction,
            "fraction_viable_within_limit": float(np.mean(self.viable_within_limit)) if n else 0.0,
            "fraction_viable": float(np.mean(self.viable)) if n else 0.0,
            "outcomes": self.outcome_counts(),
        }


def judge_map(
    model: Model, spec_controller: Any, cfg: DesignConfig, grid: GridConfig, executor: Any = None
) -> MapJudgement:
    """The designed controller on every cell of a grid (full runs, no stop at the first failure).

    Parameters
    ----------
    model : Model
        The plant and controller model.
    spec_controller : Controller
        The controller.
    cfg : DesignConfig
        Plant, horizon, thresholds and torque limit.
    grid : GridConfig
        The grid.
    executor : Executor, optional
        Where the cells run.
    """
    vcfg = cfg.viability(grid)
    knee_ax, hip_ax = grid.axes()
    K, H = np.meshgrid(knee_ax, hip_ax)
    X0 = initial_states(model, K.ravel(), H.ravel())
    ok = ~np.isnan(X0[:, 0])
    p = kernel.pack_plant(Plant(model, vcfg.plant))
    c = kernel.pack_controller(spec_controller)
    raw = run_candidates(X0[ok], p[None, :], c[None, :], engine_settings(vcfg), executor).reshape(-1, kernel.N_FIELDS)
    cells = classify(raw, X0, vcfg)
    counts = np.zeros(X0.shape[0], dtype=bool)
    crit = criteria(cfg, vcfg.n_steps, model)
    counts[ok] = judge_cells(raw, crit, cfg.weights).counts
    shape = K.shape
    m = MapJudgement(
        knee_deg=knee_ax,
        hip_deg=hip_ax,
        outcome=cells["outcome"].reshape(shape),
        counts=counts.reshape(shape),
        peak_torque_nm=cells["peak_torque_nm"].reshape(shape),
    )
    m._limit = cfg.torque_limit_nm
    return m


def criteria(cfg: DesignConfig, n_steps: int, model: Model, torque_limit_nm: float | None = None) -> Criteria:
    """When a cell counts, from the design config.

    Parameters
    ----------
    cfg : DesignConfig
        Thresholds, settling and the torque limit.
    n_steps : int
        The horizon in steps.
    model : Model
        The model (its support region).
    torque_limit_nm : float, optional
        Another torque limit (the Pareto sweep).
    """
    th = cfg.thresholds
    a = model.params.assumptions
    return Criteria(
        n_steps=n_steps,
        hyper_rad=math.radians(th.hyperextension_deg),
        band_rad=math.radians(th.settle_band_deg),
        destab_rad=math.radians(th.destabilised_deg),
        heel_m=a.support_heel_m,
        toe_m=a.support_toe_m,
        torque_limit_nm=cfg.torque_limit_nm if torque_limit_nm is None else torque_limit_nm,
        require_settled=cfg.require_settled,
    )


def design_cells(model: Model, cfg: DesignConfig) -> tuple[Array, int | None]:
    """The design set's initial states (balanced cells of the grid, then the crouch) and the crouch's index.

    Parameters
    ----------
    model : Model
        The model (Eq. 21 balances the ankle).
    cfg : DesignConfig
        The grid and the crouch.
    """
    knee_ax, hip_ax = cfg.grid.axes()
    K, H = np.meshgrid(knee_ax, hip_ax)
    X0 = initial_states(model, K.ravel(), H.ravel())
    X0 = X0[~np.isnan(X0[:, 0])]
    if X0.shape[0] == 0:
        raise ConfigError(
            f"grid: knee {list(cfg.grid.knee_deg)} deg, hip {list(cfg.grid.hip_deg)} deg: no cell has a "
            "balanced initial condition (Eq. 21)"
        )
    if not cfg.include_crouch:
        return X0, None
    xc = initial_states(model, np.array([cfg.crouch_knee_deg]), np.array([cfg.crouch_hip_deg]))
    if np.isnan(xc[0, 0]):
        raise ConfigError(
            f"crouch_knee_deg, crouch_hip_deg: the crouch knee {cfg.crouch_knee_deg:g}, hip {cfg.crouch_hip_deg:g} deg "
            "has no balanced ankle (Eq. 21)"
        )
    return np.vstack([X0, xc]), X0.shape[0]


@dataclass
class Candidate:
    """One evaluated decision vector: where it was met (run of the search) and its score."""

    x: Array
    score: Score
    stage: str


@dataclass
class DesignResult:
    """Everything a viability design found."""

    kind: str
    seed: int
    cfg: DesignConfig
    param: Parametrisation
    x: Array
    score: Score
    spec: ControllerSpec
    start_x: Array
    start_score: Score
    history: list[Generation]
    candidates: list[Candidate]
    design_map: MapJudgement
    held_out_map: MapJudgement | None
    pareto: list[dict[str, Any]]
    J: float
    stable: bool
    wall_time_s: float
    model_sha256: str
    executor: str

    def summary(self) -> dict[str, Any]:
        """The ``--json`` summary."""
        return {
            "objective": "viability",
            "type": self.kind,
            "seed": self.seed,
            "gains": dict(zip(self.param.names, self.x.tolist(), strict=True))
            if self.kind != "lqr"
            else {"P_nm_per_rad": self.spec.linear.P_nm_per_rad, "D_nm_s_per_rad": self.spec.linear.D_nm_s_per_rad}
            if self.spec.linear
            else {},
            "score": self.score.as_dict(),
            "start_score": self.start_score.as_dict(),
            "design": self.design_map.summary(),
            "held_out": self.held_out_map.summary() if self.held_out_map is not None else None,
            "pareto": self.pareto,
            "J": self.J,
            "stable": self.stable,
            "generations": len(self.history),
            "evaluations": len(self.candidates),
            "torque_limit_nm": self.cfg.torque_limit_nm,
            "torque_limit": self.cfg.torque_limit,
            "wall_time_s": self.wall_time_s,
            "executor": self.executor,
            "model_sha256": self.model_sha256,
        }


#: ``progress(stage, generation, best_score, sigma)`` after every generation
DesignProgress = Callable[[str, int, float, float], None]


def design(
    model: Model,
    kind: str,
    cfg: DesignConfig | None = None,
    seed: int = 0,
    executor: Any = None,
    progress: DesignProgress | None = None,
    start: ControllerSpec | None = None,
    start_weights: tuple[Array, Array] | None = None,
) -> DesignResult:
    """Design ``kind`` gains that maximise the viability score (see the module docstring).

    Parameters
    ----------
    model : Model
        The plant and the controller's model.
    kind : str
        ``mbc``, ``lqr`` or ``linear`` (:mod:`orthosis_cli.design.parametrisation`).
    cfg : DesignConfig, optional
        The design (default: the built-in one).
    seed : int
        The seed of CMA-ES (and of a random start).
    executor : Executor, optional
        Where candidates' cells run (default: in-process).
    progress : callable, optional
        ``progress(stage, generation, best_score, sigma)``.
    start : ControllerSpec, optional
        The start's gains (``start.kind: controller``).
    start_weights : (Q, R), optional
        The start's LQR weights (``lqr`` from a synthesis).
    """
    # the default is built per call, not at import: its guards read the ORTHOSIS_LIMIT_* of the moment
    cfg = cfg if cfg is not None else DesignConfig()
    if seed < 0:
        raise SynthesisError(f"--seed: expected a non-negative integer, got {seed}")
    t0 = time.perf_counter()
    param = make_parametrisation(
        kind,
        model,
        cfg.mbc_bounds,
        p_limit=cfg.linear_p_limit_nm_per_rad,
        d_limit=cfg.linear_d_limit_nm_s_per_rad,
        lqr_range=cfg.lqr_range,
        friction_mode=cfg.friction_mode,
        variant=cfg.variant,
        foot=cfg.plant.ankle_stiffness,
    )
    rng = np.random.default_rng(seed)
    if cfg.start.kind == "controller":
        if start is None:
            raise SynthesisError("start.kind controller: no start controller was given (start.controller or --start)")
        Q, R = start_weights if start_weights is not None else (None, None)
        x0 = param.point_of(start, model, Q, R)
    else:
        x0 = param.from_unit(rng.uniform(-1.0, 1.0, param.n))

    def objective_at(limit: float) -> ViabilityObjective:
        return design_objective(model, param, cfg, limit, executor)

    obj = objective_at(cfg.torque_limit_nm)
    candidates: list[Candidate] = []
    history: list[Generation] = []

    def search(o: ViabilityObjective, x_start: Array, cma_cfg: CMAConfig, stage: str, run_seed: int) -> Array:
        """The best point CMA-ES finds from ``x_start`` (``x_start`` itself if nothing beats it)."""
        first = o.scores([x_start])[0]
        candidates.append(Candidate(x_start, first, f"{stage} start"))

        def losses(ys: list[Array]) -> list[float]:
            xs = [param.from_unit(y) for y in ys]
            sc = o.scores(xs)
            candidates.extend(Candidate(x, s, stage) for x, s in zip(xs, sc, strict=True))
            return [-s.score for s in sc]

        def on_generation(g: Generation) -> None:
            if stage == "design":
                history.append(g)
            if progress is not None:
                progress(stage, g.generation, -g.best, g.sigma)
            stop.check()

        res = minimise(losses, param.to_unit(x_start), cma_cfg, run_seed + 1, on_generation)
        return x_start if first.score >= -res.f_best else param.from_unit(res.y_best)

    pareto: list[dict[str, Any]] = []
    with deferred_interrupts() as stop:
        try:
            x_best = search(obj, x0, cfg.cma, "design", seed)
            if cfg.pareto.enabled:
                small = replace(cfg.cma, max_generations=cfg.pareto.max_generations, restarts=0)
                for i, limit in enumerate(sorted(cfg.pareto.torque_limits_nm)):
                    o = objective_at(limit)
                    xl = search(o, x_best, small, f"pareto {limit:g} Nm", seed + 100 + i)
                    pareto.append({"torque_limit_nm": limit, "x": xl.tolist(), **o.scores([xl])[0].as_dict()})
        except KeyboardInterrupt:
            err = InterruptedRunError(
                f"synthesize: interrupted after {len(history)} generations of the design "
                f"({len(candidates)} candidates evaluated); nothing was written"
            )
            err.exit_code = stop.exit_code
            raise err from None
    start_score = candidates[0].score
    best_score = obj.scores([x_best])[0]
    pareto.append({"torque_limit_nm": cfg.torque_limit_nm, "x": x_best.tolist(), **best_score.as_dict()})
    pareto.sort(key=lambda d: d["torque_limit_nm"])
    ctl = param.controller(model, x_best)
    design_map = judge_map(model, ctl, cfg, cfg.grid, executor)
    held = None
    if cfg.held_out.enabled:
        held = judge_map(model, ctl, cfg, held_out_grid(cfg.grid, cfg.held_out.resolution), executor)
    desc = (
        f"designed {kind} on the nonlinear plant (viability objective, seed {seed}, torque limit "
        f"{cfg.torque_limit_nm:g} Nm {cfg.torque_limit}): {100 * design_map.fraction:.1f}% of the design grid"
        + (f", {100 * held.fraction:.1f}% held out" if held is not None else "")
    )
    return DesignResult(
        kind=kind,
        seed=seed,
        cfg=cfg,
        param=param,
        x=x_best,
        score=best_score,
        spec=param.spec(x_best, desc),
        start_x=x0,
        start_score=start_score,
        history=history,
        candidates=candidates,
        design_map=design_map,
        held_out_map=held,
        pareto=pareto,
        J=obj.j_of(x_best),
        stable=obj.stable(x_best),
        wall_time_s=time.perf_counter() - t0,
        model_sha256=model.digest(),
        executor=getattr(executor, "description", "1 process (in-process)"),
    )


def replace_settings(s: Array, fail_torque_nm: float) -> Array:
    """A copy of an engine settings vector with another failure torque.

    Parameters
    ----------
    s : ndarray
        Settings (:func:`orthosis_cli.sim.kernel.settings`).
    fail_torque_nm : float
        An applied torque above it is a failure.
    """
    out = s.copy()
    out[kernel.LAYOUT["S_FAIL_TORQUE"]] = fail_torque_nm
    return out


__all__ = [
    "NO_IC",
    "DesignConfig",
    "DesignResult",
    "HeldOutConfig",
    "ParetoConfig",
    "StartConfig",
    "design",
    "held_out_grid",
    "judge_map",
]
