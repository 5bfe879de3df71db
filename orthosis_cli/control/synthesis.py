r"""Controller gains by closed-loop pole placement (Sect. 3.1, 4.1): ``orthosis synthesize``.

Both syntheses minimise the objective of Eq. 18-19
(:func:`~orthosis_cli.control.objective.objective_terms`, the same function
``analyze`` reports) on the closed loop linearised about upright.

MBC (8 decision variables, Eq. 15)
    The closed-loop matrix is affine in the gains (Appendix 2), so
    :func:`~orthosis_cli.control.linearize.mbc_affine` is built once per
    model and one evaluation is a matrix-vector product plus one 6x6
    eigenvalue problem.  From each start, simulated annealing
    (:func:`scipy.optimize.dual_annealing`) runs inside the gain bounds.
LQR (24 decision variables, Eq. 24-25)
    The log-Cholesky weights of :mod:`orthosis_cli.control.lqr`, the gain from
    the Riccati equation, and a quasi-Newton search (BFGS or L-BFGS-B) from
    each start.

Starts
    ``starts`` random points that satisfy the constraints of Eq. 19 (a stable
    closed loop, every ``|P_jk|`` and ``|D_jk|`` within its limit), found by
    rejection sampling.  For the MBC, ``P`` and ``D`` are affine in the gains,
    so the set meeting the gain limits lies inside a parallelepiped spanned by
    eight of the twelve limits.  Points are drawn uniformly from that
    parallelepiped (or from the bounds box, whichever is smaller) and kept if
    they meet every constraint and the bounds: the accepted points are
    uniform over the feasible part of the box, exactly as plain sampling in
    the box would give, at a far higher acceptance rate (uniform sampling in
    [-100, 100]^8 meets the D limits about once in 10^8 draws).

Determinism
    The seed is split with :class:`numpy.random.SeedSequence`: one stream for
    the sampler, and one child per start (``spawn``) for its optimiser.  Each
    start is a pure function of its inputs and the results are collected in
    start order, so the outcome is bit-identical for any number of workers.

Selection
    ``lowest-J`` keeps the start with the smallest J (ties: the lowest start
    index); ``lowest-J-stable-feasible`` the smallest J among the starts that
    end feasible and stable (an error if there is none); ``lowest-J-screened``
    the smallest J among those whose gains also pass the nonlinear screen
    (:class:`ScreenConfig`: a crouch-to-stand on the full plant).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.config import FieldError, positive, require
from orthosis_cli.control.controllers import (
    MBC_GAIN_NAMES,
    Controller,
    ControllerSpec,
    LinearController,
    LinearGains,
    MBCGains,
    MomentumController,
)
from orthosis_cli.control.linearize import mbc_affine
from orthosis_cli.control.lqr import N_WEIGHT_VARIABLES, lqr_gain, open_loop, weights_from_vector
from orthosis_cli.control.objective import ObjectiveConfig, ObjectiveTerms, objective_terms
from orthosis_cli.errors import ConfigError, InterruptedRunError, SynthesisError
from orthosis_cli.interrupts import deferred_interrupts
from orthosis_cli.model import Model
from orthosis_cli.model.plant import PlantOptions
from orthosis_cli.sim.metrics import MetricThresholds
from orthosis_cli.sim.viability import NO_IC, OUTCOME_NAMES

Array = NDArray[Any]

SYNTHESIS_KIND = "orthosis/synthesis"
SYNTHESIS_TYPES = ("mbc", "lqr")
SELECTION_RULES = ("lowest-J", "lowest-J-stable-feasible", "lowest-J-screened")

#: J given to a weight vector whose Riccati equation cannot be solved; above any penalty an optimiser meets
CARE_FAILURE_J = 1e15
#: candidate points drawn per sampling round (the LQR checks each with a Riccati solve, ~1 ms)
_SAMPLE_BATCH = {"mbc": 4096, "lqr": 64}


@dataclass(frozen=True)
class AnnealingConfig:
    """Options of :func:`scipy.optimize.dual_annealing` for each MBC start (scipy's names)."""

    maxiter: int = 300
    initial_temp: float = 5230.0
    restart_temp_ratio: float = 2e-5
    visit: float = 2.62
    accept: float = -5.0
    maxfun: int = 10_000_000
    local_search: bool = True

    def __post_init__(self) -> None:
        require(self.maxiter >= 1, "maxiter", f"must be >= 1, got {self.maxiter}")
        require(self.maxfun >= 1, "maxfun", f"must be >= 1, got {self.maxfun}")
        require(0.01 < self.initial_temp <= 5e4, "initial_temp", f"must be in (0.01, 5e4], got {self.initial_temp}")
        require(0 < self.restart_temp_ratio < 1, "restart_temp_ratio", "must be in (0, 1)")
        require(1 < self.visit <= 3, "visit", f"must be in (1, 3], got {self.visit}")
        require(-1e4 <= self.accept <= -5, "accept", f"must be in [-1e4, -5], got {self.accept}")


@dataclass(frozen=True)
class LQRConfig:
    """Quasi-Newton search over the 24 log-Cholesky weight variables.

    ``start_range``: starts are drawn uniformly from [-start_range, start_range]^24
    (so each diagonal factor of Q and R lies in [e^-r, e^r]).  ``eps`` is the
    finite-difference step of the gradient.
    """

    method: Literal["BFGS", "L-BFGS-B"] = "BFGS"
    maxiter: int = 200
    gtol: float = 1e-5
    eps: float = 1e-6
    start_range: float = 3.0

    def __post_init__(self) -> None:
        require(self.maxiter >= 1, "maxiter", f"must be >= 1, got {self.maxiter}")
        positive(self.gtol, "gtol")
        positive(self.eps, "eps")
        positive(self.start_range, "start_range")


#: outcome names of the screen, as the viability engine classifies a run (without "no_balanced_ic")
SCREEN_OUTCOMES = OUTCOME_NAMES[:NO_IC]
#: outcome code of a start that was not screened (not feasible and stable)
NOT_SCREENED = -1
#: the viability engine's default step
SCREEN_DT_S = 1e-3


@dataclass(frozen=True)
class ScreenConfig:
    """A nonlinear check of every start's final gains, before selection.

    Pole placement sees only the linearised closed loop: many of its local minima
    hyperextend the knee or fall over once the full plant starts from a crouch
    (the paper hand-picked its controllers).  The screen runs each start's gains
    with the viability engine (:func:`orthosis_cli.sim.viability.compute_cells`:
    the full nonlinear plant of ``plant``, fixed-step RK4 at 1 ms) from every
    initial condition ``(knee_deg[i], hip_deg[i])``, at rest with the ankle
    balanced (Eq. 21), and classifies each run as ``viability`` does.  A start
    passes when every outcome is in ``accept`` and, if set, no peak torque is
    above ``max_peak_torque_nm``.  ``selection: lowest-J-screened`` chooses among
    the starts that pass.
    """

    enabled: bool = True
    #: the crouched start of Sect. 4.1 by default (the same as configs/paper/simulate.yaml)
    knee_deg: tuple[float, ...] = (-23.6,)
    hip_deg: tuple[float, ...] = (54.0,)
    duration_s: float = 5.0
    plant: PlantOptions = PlantOptions()
    thresholds: MetricThresholds = MetricThresholds()
    #: ZMP exits are accepted by default: with the pendulum's own 10.5 kg the paper's gains leave too
    accept: tuple[str, ...] = ("viable", "zmp_exit")
    max_peak_torque_nm: float | None = None

    def __post_init__(self) -> None:
        require(len(self.knee_deg) >= 1, "knee_deg", "needs at least one initial condition")
        require(
            len(self.knee_deg) == len(self.hip_deg),
            "hip_deg",
            f"must pair with knee_deg: {len(self.hip_deg)} values against {len(self.knee_deg)}",
        )
        positive(self.duration_s, "duration_s")
        require(len(self.accept) >= 1, "accept", "needs at least one outcome")
        for name in self.accept:
            require(
                name in SCREEN_OUTCOMES,
                "accept",
                f"expected outcomes among {', '.join(SCREEN_OUTCOMES)}, got {name!r}",
            )
        if self.max_peak_torque_nm is not None:
            positive(self.max_peak_torque_nm, "max_peak_torque_nm")
        n = self.duration_s / SCREEN_DT_S
        require(abs(n - round(n)) < 1e-6, "duration_s", f"must be a whole number of {SCREEN_DT_S * 1e3:g} ms steps")

    @property
    def initial_conditions(self) -> list[list[float]]:
        return [[k, h] for k, h in zip(self.knee_deg, self.hip_deg, strict=True)]


@dataclass(frozen=True)
class SynthesisConfig:
    """Everything ``orthosis synthesize`` needs besides the model, the type and the seed."""

    objective: ObjectiveConfig = ObjectiveConfig()
    friction_mode: Literal["viscous", "smoothed", "paper"] = "viscous"
    starts: int = 100
    #: lower and upper bound of every MBC gain (the annealing box; paper: -100, 100)
    bounds: tuple[float, float] = (-100.0, 100.0)
    #: most candidate points the start sampler may draw in total
    sampling_budget: int = 200_000
    selection: Literal["lowest-J", "lowest-J-stable-feasible", "lowest-J-screened"] = "lowest-J"
    annealing: AnnealingConfig = AnnealingConfig()
    lqr: LQRConfig = LQRConfig()
    screen: ScreenConfig = ScreenConfig()

    def __post_init__(self) -> None:
        require(self.starts >= 1, "starts", f"must be >= 1, got {self.starts}")
        lo, hi = self.bounds
        if not lo < hi:
            raise FieldError("bounds", f"lower bound must be below the upper bound, got [{lo:g}, {hi:g}]")
        require(
            self.sampling_budget >= self.starts,
            "sampling_budget",
            f"must be at least starts ({self.starts}), got {self.sampling_budget}",
        )
        if self.selection == "lowest-J-screened" and not self.screen.enabled:
            raise FieldError("selection", "lowest-J-screened needs screen.enabled: true")


# -- problems: one objective evaluation each --------------------------------------------


def _is_stable(eig: Array) -> bool:
    return bool(np.all(eig.real < 0))


@dataclass(frozen=True)
class Evaluation:
    """Everything the objective saw for one decision vector."""

    terms: ObjectiveTerms
    eigenvalues: Array
    A: Array
    P: Array
    D: Array

    @property
    def ok(self) -> bool:
        """Feasible (zero penalty) and strictly stable."""
        return self.terms.feasible and _is_stable(self.eigenvalues)


@dataclass(frozen=True)
class MBCProblem:
    """J of the eight MBC gains through the affine closed loop A(k) = A0 + sum k_i A_i.

    ``W`` stacks the flattened A_i, P_i and D_i (8 x 48) so that one
    evaluation is one vector-matrix product, one 6x6 eigenvalue problem and
    :func:`objective_terms`.
    """

    c: Array
    W: Array
    objective: ObjectiveConfig

    n_variables = 8

    @classmethod
    def build(cls, model: Model, friction_mode: str, objective: ObjectiveConfig) -> MBCProblem:
        aff = mbc_affine(model, friction_mode)
        c = np.concatenate([aff.A0.ravel(), aff.P0.ravel(), aff.D0.ravel()])
        W = np.concatenate([aff.Ak.reshape(8, 36), aff.Pk.reshape(8, 6), aff.Dk.reshape(8, 6)], axis=1)
        return cls(c=c, W=W, objective=objective)

    def _split(self, y: Array) -> tuple[Array, Array, Array]:
        lead = y.shape[:-1]
        return y[..., :36].reshape(*lead, 6, 6), y[..., 36:42].reshape(*lead, 2, 3), y[..., 42:].reshape(*lead, 2, 3)

    def value(self, x: Array) -> float:
        A, P, D = self._split(self.c + x @ self.W)
        return objective_terms(np.linalg.eigvals(A), P, D, self.objective).J

    def evaluate(self, x: ArrayLike) -> Evaluation:
        A, P, D = self._split(self.c + np.asarray(x, dtype=float) @ self.W)
        eig = np.linalg.eigvals(A)
        return Evaluation(objective_terms(eig, P, D, self.objective), eig, A, P, D)

    def feasible_batch(self, X: Array) -> NDArray[np.bool_]:
        """Which rows of X (N x 8) meet every constraint of Eq. 19 (vectorised)."""
        A, P, D = self._split(self.c + X @ self.W)
        cfg = self.objective
        p_ok = np.all(np.abs(P) <= cfg.p_limit_nm_per_rad, axis=(-2, -1))
        d_ok = np.all(np.abs(D) <= cfg.d_limit_nm_s_per_rad, axis=(-2, -1))
        ok: NDArray[np.bool_] = np.asarray(p_ok & d_ok, dtype=bool)
        if np.any(ok):
            ok[ok] = (np.linalg.eigvals(A[ok]).real < 0).all(axis=-1)
        return ok

    def gain_map(self) -> tuple[Array, Array, Array]:
        """(y0, M, limits): the 12 entries of P and D are y0 + M k, each bounded by its limit."""
        y0 = self.c[36:]
        M = self.W[:, 36:].T
        cfg = self.objective
        lim = np.concatenate([np.full(6, cfg.p_limit_nm_per_rad), np.full(6, cfg.d_limit_nm_s_per_rad)])
        return y0, M, lim


@dataclass(frozen=True)
class LQRProblem:
    """J of the 24 log-Cholesky weight variables through the Riccati gain."""

    A: Array
    B: Array
    objective: ObjectiveConfig

    n_variables = N_WEIGHT_VARIABLES

    @classmethod
    def build(cls, model: Model, friction_mode: str, objective: ObjectiveConfig) -> LQRProblem:
        from orthosis_cli.control.linearize import linear_plant

        A, B = open_loop(linear_plant(model, friction_mode))
        return cls(A=A, B=B, objective=objective)

    def gain(self, x: ArrayLike) -> Array:
        """K (2x6) of u = -K [q - q0; qdot]."""
        Q, R = weights_from_vector(x)
        return lqr_gain(self.A, self.B, Q, R)[0]

    def evaluate(self, x: ArrayLike) -> Evaluation:
        K = self.gain(x)
        A = self.A - self.B @ K
        eig = np.linalg.eigvals(A)
        # Eq. 20 Jacobians of u = -P (q - q0) - D qdot
        P, D = -K[:, :3], -K[:, 3:]
        return Evaluation(objective_terms(eig, P, D, self.objective), eig, A, P, D)

    def value(self, x: Array) -> float:
        if not np.all(np.isfinite(x)):
            return CARE_FAILURE_J
        try:
            return self.evaluate(x).terms.J
        except SynthesisError:
            return CARE_FAILURE_J

    def feasible_batch(self, X: Array) -> NDArray[np.bool_]:
        out = np.zeros(len(X), dtype=bool)
        for i, x in enumerate(X):
            try:
                out[i] = self.evaluate(x).ok
            except SynthesisError:
                out[i] = False
        return out


Problem = MBCProblem | LQRProblem


def build_problem(model: Model, kind: str, cfg: SynthesisConfig) -> Problem:
    if kind == "mbc":
        return MBCProblem.build(model, cfg.friction_mode, cfg.objective)
    if kind == "lqr":
        return LQRProblem.build(model, cfg.friction_mode, cfg.objective)
    raise SynthesisError(f"--type: expected one of {', '.join(SYNTHESIS_TYPES)}, got {kind!r}")


# -- start sampling ----------------------------------------------------------------------


@dataclass(frozen=True)
class Proposal:
    """Uniform candidates on a parallelepiped ``k = offset + T u`` with ``u`` in [-1, 1]^n."""

    offset: Array
    T: Array
    volume: float

    def draw(self, rng: np.random.Generator, n: int) -> Array:
        u = rng.uniform(-1.0, 1.0, size=(n, self.T.shape[1]))
        return self.offset + u @ self.T.T


def mbc_proposal(problem: MBCProblem, bounds: tuple[float, float]) -> Proposal:
    """The smaller of the bounds box and the tightest parallelepiped of eight gain limits.

    Each choice of eight of the twelve entries of P and D whose map from the
    gains is invertible bounds the gains to a parallelepiped containing every
    point that meets the limits; its volume is prod(2 limit) / |det|.
    """
    lo, hi = bounds
    n = problem.n_variables
    box = Proposal(offset=np.full(n, (lo + hi) / 2), T=np.eye(n) * (hi - lo) / 2, volume=(hi - lo) ** n)
    y0, M, lim = problem.gain_map()
    best: Proposal | None = None
    for rows in itertools.combinations(range(M.shape[0]), n):
        S = M[list(rows)]
        det = abs(float(np.linalg.det(S)))
        if det < 1e-12 * max(1.0, float(np.abs(S).max())) ** n:
            continue
        vol = float(np.prod(2 * lim[list(rows)])) / det
        if best is None or vol < best.volume:
            Sinv = np.linalg.inv(S)
            # y_S = y0_S + S k in [-lim_S, lim_S]  =>  k = S^-1 (u * lim_S - y0_S)
            best = Proposal(offset=-Sinv @ y0[list(rows)], T=Sinv * lim[list(rows)], volume=vol)
    return best if best is not None and best.volume < box.volume else box


def sample_starts(problem: Problem, cfg: SynthesisConfig, rng: np.random.Generator) -> tuple[Array, int]:
    """``cfg.starts`` feasible start points (in draw order) and the number of candidates drawn."""
    if isinstance(problem, MBCProblem):
        proposal = mbc_proposal(problem, cfg.bounds)
        lo, hi = cfg.bounds
        batch = _SAMPLE_BATCH["mbc"]
    else:
        batch = _SAMPLE_BATCH["lqr"]
        r = cfg.lqr.start_range
        n = problem.n_variables
        proposal = Proposal(offset=np.zeros(n), T=np.eye(n) * r, volume=(2 * r) ** n)
        lo, hi = -math.inf, math.inf
    found: list[Array] = []
    drawn = 0
    while len(found) < cfg.starts and drawn < cfg.sampling_budget:
        n_draw = min(batch, cfg.sampling_budget - drawn)
        cand = proposal.draw(rng, n_draw)
        drawn += n_draw
        inside = np.all((cand >= lo) & (cand <= hi), axis=1)
        ok = np.zeros(len(cand), dtype=bool)
        if np.any(inside):
            ok[inside] = problem.feasible_batch(cand[inside])
        found.extend(cand[ok][: cfg.starts - len(found)])
    if not found:
        raise SynthesisError(
            f"no feasible start found in {drawn} samples (sampling_budget): no point met Eq. 19's constraints "
            f"(stable, |P| <= {cfg.objective.p_limit_nm_per_rad:g}, |D| <= {cfg.objective.d_limit_nm_s_per_rad:g}); "
            "raise it with --set sampling_budget=N"
        )
    if len(found) < cfg.starts:
        raise SynthesisError(
            f"only {len(found)} of {cfg.starts} feasible starts found in {drawn} samples (sampling_budget); "
            "raise it with --set sampling_budget=N or lower starts"
        )
    return np.array(found), drawn


# -- one start -----------------------------------------------------------------------


@dataclass(frozen=True)
class StartTask:
    """Everything one start needs (picklable: it travels to worker processes)."""

    index: int
    problem: Problem
    x0: Array
    seed: np.random.SeedSequence
    cfg: SynthesisConfig


@dataclass(frozen=True)
class StartResult:
    index: int
    x0: Array
    x: Array
    J: float
    iterations: int
    evaluations: int
    feasible: bool


def run_start(task: StartTask) -> StartResult:
    """Optimise from one start: annealing for the MBC, quasi-Newton for the LQR."""
    from scipy.optimize import dual_annealing, minimize

    problem = task.problem
    cfg = task.cfg
    if isinstance(problem, MBCProblem):
        a = cfg.annealing
        lo, hi = cfg.bounds
        res = dual_annealing(
            problem.value,
            bounds=[(lo, hi)] * problem.n_variables,
            x0=task.x0,
            maxiter=a.maxiter,
            initial_temp=a.initial_temp,
            restart_temp_ratio=a.restart_temp_ratio,
            visit=a.visit,
            accept=a.accept,
            maxfun=a.maxfun,
            no_local_search=not a.local_search,
            rng=np.random.default_rng(task.seed),
        )
    else:
        q = cfg.lqr
        opts: dict[str, Any] = {"maxiter": q.maxiter, "gtol": q.gtol, "eps": q.eps}
        res = minimize(problem.value, task.x0, method=q.method, options=opts)
    x = np.asarray(res.x, dtype=float)
    # an optimiser may report its best value; keep the start if it is better than where it ended
    if problem.value(x) > problem.value(task.x0):
        x = task.x0.copy()
    ev = problem.evaluate(x)
    return StartResult(
        index=task.index,
        x0=task.x0,
        x=x,
        J=ev.terms.J,
        iterations=int(getattr(res, "nit", 0)),
        evaluations=int(getattr(res, "nfev", 0)),
        feasible=ev.ok,
    )


# -- the nonlinear screen ----------------------------------------------------------------


@dataclass(frozen=True)
class ScreenResult:
    """Rows: starts; columns: the screen's initial conditions.  Outcome codes index SCREEN_OUTCOMES."""

    outcome: Array  # int8, NOT_SCREENED for starts that are not feasible and stable
    peak_torque_nm: Array
    settling_time_s: Array
    zmp_min_m: Array
    zmp_max_m: Array
    passed: Array  # (n_starts,) bool

    def outcomes_of(self, i: int) -> list[str]:
        return ["not_screened" if c == NOT_SCREENED else SCREEN_OUTCOMES[c] for c in self.outcome[i]]

    def counts(self) -> dict[str, int]:
        """How many screened runs ended in each outcome (outcomes that occurred, in code order)."""
        codes, counts = np.unique(self.outcome[self.outcome != NOT_SCREENED], return_counts=True)
        return {SCREEN_OUTCOMES[c]: n for c, n in zip(codes.tolist(), counts.tolist(), strict=True)}

    def describe_counts(self) -> str:
        """``"12 both, 3 destabilised, ..."`` over every screened run."""
        return describe_counts(self.counts())

    def of_start(self, i: int) -> dict[str, Any]:
        return {
            "outcomes": self.outcomes_of(i),
            "peak_torque_nm": self.peak_torque_nm[i].tolist(),
            "settling_time_s": [None if math.isnan(v) else v for v in self.settling_time_s[i].tolist()],
            "zmp_range_m": np.stack([self.zmp_min_m[i], self.zmp_max_m[i]], axis=-1).tolist(),
            "passed": bool(self.passed[i]),
        }


def describe_counts(counts: dict[str, int]) -> str:
    return ", ".join(f"{n} {name}" for name, n in counts.items()) or "no start was feasible and stable"


def controller_of(model: Model, problem: MBCProblem | LQRProblem, x: ArrayLike) -> Controller:
    """The controller a decision vector stands for."""
    xa = np.asarray(x, dtype=float)
    if isinstance(problem, MBCProblem):
        return MomentumController(model, MBCGains.from_array(xa))
    K = problem.gain(xa)
    return LinearController(K[:, :3], K[:, 3:])


def check_screen(model: Model, cfg: ScreenConfig) -> None:
    """Every initial condition of the screen must have a balanced ankle (checked before any start runs)."""
    from orthosis_cli.sim.viability import initial_states

    X0 = initial_states(model, np.array(cfg.knee_deg), np.array(cfg.hip_deg))
    for k, h, q1 in zip(cfg.knee_deg, cfg.hip_deg, X0[:, 0], strict=True):
        if math.isnan(q1):
            raise ConfigError(f"screen: knee {k:g} deg, hip {h:g} deg has no balanced ankle angle (Eq. 21)")


def screen_starts(
    model: Model, problem: MBCProblem | LQRProblem, starts: list[StartResult], cfg: ScreenConfig
) -> ScreenResult:
    """Run every feasible, stable start's gains on the nonlinear plant (see :class:`ScreenConfig`)."""
    from orthosis_cli.sim.viability import ViabilityConfig, compute_cells

    check_screen(model, cfg)
    knee, hip = np.array(cfg.knee_deg), np.array(cfg.hip_deg)
    vcfg = ViabilityConfig(duration_s=cfg.duration_s, plant=cfg.plant, thresholds=cfg.thresholds)
    n, m = len(starts), knee.size
    outcome = np.full((n, m), NOT_SCREENED, dtype=np.int8)
    fields = {k: np.full((n, m), np.nan) for k in ("peak_torque_nm", "settling_time_s", "zmp_min_m", "zmp_max_m")}
    accept = [SCREEN_OUTCOMES.index(a) for a in cfg.accept]
    passed = np.zeros(n, dtype=bool)
    for s in starts:
        if not s.feasible:
            continue
        cells = compute_cells(model, controller_of(model, problem, s.x), vcfg, knee, hip)
        outcome[s.index] = cells["outcome"]
        for name, v in fields.items():
            v[s.index] = cells[name]
        ok = bool(np.isin(cells["outcome"], accept).all())
        if cfg.max_peak_torque_nm is not None:
            ok = ok and bool(np.all(cells["peak_torque_nm"] <= cfg.max_peak_torque_nm))
        passed[s.index] = ok
    return ScreenResult(outcome=outcome, passed=passed, **fields)


# -- the whole synthesis --------------------------------------------------------------


@dataclass(frozen=True)
class SynthesisResult:
    kind: str
    seed: int
    cfg: SynthesisConfig
    starts: list[StartResult]
    chosen_index: int
    chosen: Evaluation
    spec: ControllerSpec
    samples_drawn: int
    wall_time_s: float
    model_sha256: str
    executor: str
    #: LQR only: the chosen weights
    Q: Array | None = None
    R: Array | None = None
    screen: ScreenResult | None = None

    @property
    def chosen_start(self) -> StartResult:
        return self.starts[self.chosen_index]

    @property
    def n_feasible(self) -> int:
        return sum(s.feasible for s in self.starts)

    @property
    def stable(self) -> bool:
        return _is_stable(self.chosen.eigenvalues)

    def sorted_eigenvalues(self) -> Array:
        return np.array(sorted(self.chosen.eigenvalues, key=lambda z: (z.real, z.imag)))

    def gains_dict(self) -> dict[str, Any]:
        if self.spec.mbc is not None:
            return dict(zip(MBC_GAIN_NAMES, self.spec.mbc.as_array().tolist(), strict=True))
        assert self.spec.linear is not None
        return {"P_nm_per_rad": self.spec.linear.P_nm_per_rad, "D_nm_s_per_rad": self.spec.linear.D_nm_s_per_rad}

    def summary(self) -> dict[str, Any]:
        return {
            "type": self.kind,
            "seed": self.seed,
            "J": self.chosen.terms.as_dict(),
            "stable": self.stable,
            "feasible": self.chosen.ok,
            "eigenvalues": [[float(z.real), float(z.imag)] for z in self.sorted_eigenvalues()],
            "gains": self.gains_dict(),
            "P": self.chosen.P.tolist(),
            "D": self.chosen.D.tolist(),
            "chosen_start": self.chosen_index,
            "selection": self.cfg.selection,
            "n_starts": len(self.starts),
            "n_feasible": self.n_feasible,
            "samples_drawn": self.samples_drawn,
            "friction_mode": self.cfg.friction_mode,
            "wall_time_s": self.wall_time_s,
            "executor": self.executor,
            "model_sha256": self.model_sha256,
            "screen": self.screen_summary(),
        }

    def screen_summary(self) -> dict[str, Any] | None:
        """The screen's verdict on the chosen start and on the lowest-J start (None when it did not run)."""
        if self.screen is None:
            return None
        low = select(self.starts, "lowest-J")
        sc = self.cfg.screen
        return {
            "initial_conditions_deg": sc.initial_conditions,
            "accept": list(sc.accept),
            "max_peak_torque_nm": sc.max_peak_torque_nm,
            "screened": int(np.sum(self.screen.outcome[:, 0] != NOT_SCREENED)),
            "passed": int(self.screen.passed.sum()),
            "counts": self.screen.counts(),
            "chosen": self.screen.of_start(self.chosen_index),
            "lowest_J": {"start": low, "J": self.starts[low].J, **self.screen.of_start(low)},
        }


def select(starts: list[StartResult], rule: str, screen: ScreenResult | None = None) -> int:
    """Index of the chosen start under a selection rule (ties: the lowest index)."""
    if rule == "lowest-J":
        pool = starts
    elif rule == "lowest-J-stable-feasible":
        pool = [s for s in starts if s.feasible]
        if not pool:
            raise SynthesisError("selection lowest-J-stable-feasible: no start ended feasible and stable")
    elif rule == "lowest-J-screened":
        if screen is None:
            raise SynthesisError("selection lowest-J-screened: the screen did not run (screen.enabled: false)")
        pool = [s for s in starts if s.feasible and screen.passed[s.index]]
        if not pool:
            raise SynthesisError(
                f"selection lowest-J-screened: none of the {len(starts)} starts passed the screen "
                f"({screen.describe_counts()}); relax screen.accept or screen.max_peak_torque_nm, "
                "or run more starts"
            )
    else:
        raise SynthesisError(f"selection: expected one of {', '.join(SELECTION_RULES)}, got {rule!r}")
    return min(pool, key=lambda s: (s.J, s.index)).index


ProgressFn = Callable[[int, int, float], None]


def synthesize(
    model: Model,
    kind: str,
    cfg: SynthesisConfig = SynthesisConfig(),
    seed: int = 0,
    executor: Any = None,
    progress: ProgressFn | None = None,
) -> SynthesisResult:
    """Multistart synthesis of MBC or LQR gains minimising Eq. 18-19.

    Parameters
    ----------
    model : the plant model (linearised about upright in ``cfg.friction_mode``).
    kind : ``"mbc"`` or ``"lqr"``.
    seed : root seed; the sampler and each start get independent child streams.
    executor : a :mod:`orthosis_cli.parallel` executor (default: in-process).
    progress : called as ``progress(done, total, best_J)`` after every finished start.
    """
    from orthosis_cli.parallel import SerialExecutor

    if seed < 0:
        raise SynthesisError(f"--seed: expected a non-negative integer, got {seed}")
    t0 = time.perf_counter()
    if cfg.screen.enabled:
        check_screen(model, cfg.screen)
    problem = build_problem(model, kind, cfg)
    sampler_seq, starts_seq = np.random.SeedSequence(seed).spawn(2)
    x0s, drawn = sample_starts(problem, cfg, np.random.default_rng(sampler_seq))
    tasks = [
        StartTask(index=i, problem=problem, x0=x0, seed=s, cfg=cfg)
        for i, (x0, s) in enumerate(zip(x0s, starts_seq.spawn(len(x0s)), strict=True))
    ]
    ex = executor if executor is not None else SerialExecutor()
    results: list[StartResult | None] = [None] * len(tasks)
    best = math.inf
    done = 0
    # Ctrl-C / SIGTERM are taken between two finished starts (interrupts.py): never lost in a callback
    with deferred_interrupts() as stop:
        try:
            for done, (i, r) in enumerate(ex.imap_unordered(run_start, tasks), start=1):
                results[i] = r
                best = min(best, r.J)
                if progress is not None:
                    progress(done, len(tasks), best)
                stop.check()
        except KeyboardInterrupt:
            err = InterruptedRunError(
                f"synthesize: interrupted after {done} of {len(tasks)} starts; nothing was written"
            )
            err.exit_code = stop.exit_code
            raise err from None
    starts = [r for r in results if r is not None]
    assert len(starts) == len(tasks)
    screen = screen_starts(model, problem, starts, cfg.screen) if cfg.screen.enabled else None
    idx = select(starts, cfg.selection, screen)
    x = starts[idx].x
    ev = problem.evaluate(x)
    Q = R = None
    if isinstance(problem, MBCProblem):
        spec = ControllerSpec(
            type="mbc",
            mbc=MBCGains.from_array(x),
            description=f"synthesized MBC (seed {seed}, start {idx}, J = {ev.terms.J:.4f}, {cfg.friction_mode})",
        )
    else:
        K = problem.gain(x)
        Q, R = weights_from_vector(x)
        spec = ControllerSpec(
            type="linear",
            linear=LinearGains(P_nm_per_rad=K[:, :3].tolist(), D_nm_s_per_rad=K[:, 3:].tolist()),
            description=f"synthesized LQR (seed {seed}, start {idx}, J = {ev.terms.J:.4f}, {cfg.friction_mode})",
        )
    return SynthesisResult(
        kind=kind,
        seed=seed,
        cfg=cfg,
        starts=starts,
        chosen_index=idx,
        chosen=ev,
        spec=spec,
        samples_drawn=drawn,
        wall_time_s=time.perf_counter() - t0,
        model_sha256=model.digest(),
        executor=getattr(ex, "description", type(ex).__name__),
        Q=Q,
        R=R,
        screen=screen,
    )


# -- the artefact ----------------------------------------------------------------------


def yaml_path_for(out: str | Path) -> Path:
    """The default YAML copy of a synthesis artefact: same folder and stem, ``.yaml``."""
    return Path(out).with_suffix(".yaml")


def resolve_outputs(out: str | Path, yaml_out: str | Path | None, overwrite: bool) -> tuple[Path, Path]:
    """Check both outputs before any work: ``out`` is HDF5, the YAML copy differs from it, neither exists."""
    from orthosis_cli import artefacts

    out_p = Path(out)
    if not artefacts.has_hdf5_suffix(out_p):
        raise ConfigError(f"{out_p}: --out must be an HDF5 file (.h5); the YAML copy goes to --yaml-out")
    yaml_p = Path(yaml_out) if yaml_out is not None else yaml_path_for(out_p)
    if yaml_p.suffix.lower() not in artefacts.YAML_SUFFIXES:
        raise ConfigError(f"{yaml_p}: --yaml-out must be a .yaml file")
    artefacts.check_output(out_p, overwrite)
    artefacts.check_output(yaml_p, overwrite)
    return out_p, yaml_p


def write_result(
    result: SynthesisResult,
    out: str | Path,
    yaml_out: str | Path | None,
    inputs: Sequence[str | Path | None],
    overwrite: bool = False,
) -> tuple[Path, Path]:
    """Write the HDF5 artefact (kind ``orthosis/synthesis``) and the YAML gains (kind ``orthosis/controller``).

    Both are written atomically, and neither is renamed into place unless both
    were written completely.
    """
    import yaml

    from orthosis_cli import artefacts
    from orthosis_cli.config import dump_yaml
    from orthosis_cli.control.controllers import CONTROLLER_KIND, spec_to_mapping

    out_p, yaml_p = resolve_outputs(out, yaml_out, overwrite)
    cfg_yaml = dump_yaml(result.cfg)
    extra = {
        "seed": result.seed,
        "model_sha256": result.model_sha256,
        "synthesis_type": result.kind,
        "selection": result.cfg.selection,
        "friction_mode": result.cfg.friction_mode,
    }
    spec_map = spec_to_mapping(result.spec)
    h5_prov = artefacts.Provenance.for_inputs(SYNTHESIS_KIND, list(inputs), cfg_yaml, **extra)
    yaml_prov = artefacts.Provenance.for_inputs(CONTROLLER_KIND, list(inputs), cfg_yaml, **extra)
    doc = yaml_prov.as_yaml_header()
    doc.update(spec_map)
    ev = result.chosen
    eig = result.sorted_eigenvalues()
    starts = result.starts
    with artefacts.atomic_path(yaml_p, overwrite) as tmp_yaml, artefacts.write_h5(out_p, h5_prov, overwrite) as fh:
        fh["spec_yaml"] = yaml.safe_dump(spec_map, sort_keys=False, default_flow_style=None)
        g = fh.create_group("chosen")
        g.attrs["start_index"] = result.chosen_index
        g.attrs["stable"] = result.stable
        g.attrs["feasible"] = ev.ok
        for k, v in ev.terms.as_dict().items():
            g.attrs[k] = v
        if result.kind == "mbc":
            g["gains"] = np.asarray(result.chosen_start.x)
            g["gains"].attrs["names"] = ",".join(MBC_GAIN_NAMES)
        else:
            assert result.spec.linear is not None and result.Q is not None and result.R is not None
            g["gains"] = np.hstack([result.spec.linear.P, result.spec.linear.D])
            g["gains"].attrs["description"] = "K (2x6) of u = -K [q - q0; qdot]; rows knee, hip"
            g["Q"] = result.Q
            g["R"] = result.R
        g["J"] = ev.terms.J
        for k, v in ev.terms.as_dict().items():
            g["J"].attrs[k] = v
        g["eigenvalues"] = np.stack([eig.real, eig.imag], axis=-1)
        g["eigenvalues"].attrs["columns"] = "real,imag"
        g["A"] = ev.A
        g["P"] = ev.P
        g["D"] = ev.D
        g["P"].attrs["description"] = "dK/dq at upright (Eq. 20), Nm/rad"
        g["D"].attrs["description"] = "dK/dqdot at upright (Eq. 20), Nm s/rad"
        s = fh.create_group("starts")
        s.attrs["samples_drawn"] = result.samples_drawn
        s.attrs["variables"] = ",".join(MBC_GAIN_NAMES) if result.kind == "mbc" else "log-Cholesky Q (21), R (3)"
        s["start_points"] = np.array([r.x0 for r in starts])
        s["final_points"] = np.array([r.x for r in starts])
        s["J"] = np.array([r.J for r in starts])
        s["iterations"] = np.array([r.iterations for r in starts], dtype=np.int64)
        s["evaluations"] = np.array([r.evaluations for r in starts], dtype=np.int64)
        s["feasible"] = np.array([r.feasible for r in starts], dtype=bool)
        if result.screen is not None:
            sc = result.cfg.screen
            scr = s.create_group("screen")
            scr.attrs["description"] = (
                "each feasible, stable start's gains on the nonlinear plant from each initial condition "
                "(columns); outcome codes index outcome_names, -1 = not screened"
            )
            scr.attrs["outcome_names"] = ",".join(SCREEN_OUTCOMES)
            scr.attrs["initial_conditions_deg"] = np.array(sc.initial_conditions)
            scr.attrs["accept"] = ",".join(sc.accept)
            for name in ("outcome", "peak_torque_nm", "settling_time_s", "zmp_min_m", "zmp_max_m", "passed"):
                scr[name] = getattr(result.screen, name)
            g.attrs["screen_passed"] = bool(result.screen.passed[result.chosen_index])
        tmp_yaml.write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None), encoding="utf-8")
    return out_p, yaml_p
