r"""The nonlinear screen of synthesized gains: each start's controller standing the full plant up.

Pole placement sees only the linearised closed loop: many of its local minima
hyperextend the knee or fall over once the full plant starts from a crouch (the
paper hand-picked its controllers).  The screen runs each feasible, stable
start's gains with the viability engine (:func:`orthosis_cli.sim.viability.compute_cells`)
and classifies each run as ``viability`` does; ``selection: lowest-J-screened``
then chooses among the starts that pass.  It is handed to
:func:`orthosis_cli.control.synthesis.synthesize` as a callable
(:func:`make_screen`).

The screen's default is **looser** than the common rule of
:data:`orthosis_cli.sim.verdict.SUCCESS_OUTCOMES` that viability, robustness and a design use: it also
passes ``zmp_exit``, which they count as a failure (with the pendulum's own 10.47 kg in the ZMP the
paper's gains, and all but a few of the shipped synthesis's starts, leave the support region; the
common rule passes no LQR start of ``configs/paper/synthesize_lqr.yaml``).  Nor does it ask that a run
ends settled.  Its output says which rule it used (``rule``, ``accepted_failures``); ``accept:
[viable]`` screens by the common rule.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.config import NO_LIMIT, positive, require
from orthosis_cli.control.multistart import StartResult
from orthosis_cli.control.problems import Problem, controller_of
from orthosis_cli.control.synthesis import ScreenFn
from orthosis_cli.errors import ConfigError
from orthosis_cli.model import Model
from orthosis_cli.model.plant import PlantOptions
from orthosis_cli.sim import verdict
from orthosis_cli.sim.metrics import MetricThresholds
from orthosis_cli.sim.scenario import Scenario
from orthosis_cli.sim.viability import NO_IC, OUTCOME_NAMES, ViabilityConfig, compute_cells, initial_states

Array = NDArray[Any]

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

    The default ``accept`` is looser than the common rule
    (:data:`~orthosis_cli.sim.verdict.SUCCESS_OUTCOMES`): a ZMP exit passes the
    screen, though viability, robustness and a design count it as a failure
    (:attr:`rule`, :attr:`accepted_failures`).  ``accept=("viable",)`` is the
    common rule.
    """

    enabled: bool = True
    #: the crouched start of Sect. 4.1 by default (the same as configs/paper/simulate.yaml)
    knee_deg: tuple[float, ...] = (-23.6,)
    hip_deg: tuple[float, ...] = (54.0,)
    duration_s: float = 5.0
    plant: PlantOptions = PlantOptions()
    thresholds: MetricThresholds = MetricThresholds()
    #: looser than the common rule by default: a ZMP exit passes here, though viability, robustness and a design
    #: count it as a failure.  With the pendulum's own 10.47 kg in the ZMP the paper's gains leave the support
    #: region too, and the common rule (``[viable]``) passes no LQR start of the shipped synthesis
    accept: tuple[str, ...] = ("viable", "zmp_exit")
    #: null (or inf): no limit
    max_peak_torque_nm: float | None = field(default=None, metadata=NO_LIMIT)

    def __post_init__(self) -> None:
        require(len(self.knee_deg) >= 1, "knee_deg", "needs at least one initial condition")
        require(
            len(self.knee_deg) == len(self.hip_deg),
            "hip_deg",
            f"must pair with knee_deg: {len(self.hip_deg)} values against {len(self.knee_deg)}",
        )
        require(len(self.accept) >= 1, "accept", "needs at least one outcome")
        for name in self.accept:
            require(
                name in SCREEN_OUTCOMES,
                "accept",
                f"expected outcomes among {', '.join(SCREEN_OUTCOMES)}, got {name!r}",
            )
        if self.max_peak_torque_nm is not None:
            positive(self.max_peak_torque_nm, "max_peak_torque_nm")
        # a standing-up motion of more than an hour is no screen (1e308 overflowed the step count below: exit 70)
        require(self.duration_s <= 3600.0, "duration_s", f"must be at most 3600 s, got {self.duration_s!r}")
        Scenario(
            self.duration_s, SCREEN_DT_S, self.plant, self.thresholds, "duration_s", f"{SCREEN_DT_S * 1e3:g} ms steps"
        ).check(step_limit=False)

    @property
    def initial_conditions(self) -> list[list[float]]:
        """``[[knee_deg, hip_deg], ...]`` of every run."""
        return [[k, h] for k, h in zip(self.knee_deg, self.hip_deg, strict=True)]

    @property
    def rule(self) -> str:
        """``"common"`` (``accept`` is viability's, robustness's and a design's rule) or ``"looser"``."""
        return verdict.rule_of(self.accept)

    @property
    def accepted_failures(self) -> list[str]:
        """The accepted outcomes that viability, robustness and a design count as failures."""
        return list(verdict.accepted_failures(self.accept))

    def describe_rule(self) -> str:
        """One line: the rule the screen passes starts by, against the common one."""
        head = f"rule: {self.rule} (screen.accept: {', '.join(self.accept)})"
        fails = self.accepted_failures
        if not fails:
            return f"{head}, as viability, robustness and design judge a run"
        return f"{head}: viability, robustness and design count {', '.join(fails)} as a failure"


@dataclass(frozen=True)
class ScreenResult:
    """Rows: starts; columns: the screen's initial conditions.  Outcome codes index SCREEN_OUTCOMES."""

    outcome: Array  # int8, NOT_SCREENED for starts that are not feasible and stable
    peak_torque_nm: Array
    settling_time_s: Array
    zmp_min_m: Array
    zmp_max_m: Array
    passed: Array  # (n_starts,) bool
    config: ScreenConfig = field(default_factory=ScreenConfig)

    def outcomes_of(self, i: int) -> list[str]:
        """Outcome names of start ``i``'s runs (``not_screened`` when it was not run).

        Parameters
        ----------
        i : int
            Start index (a row of the result).
        """
        return ["not_screened" if c == NOT_SCREENED else SCREEN_OUTCOMES[c] for c in self.outcome[i]]

    def counts(self) -> dict[str, int]:
        """How many screened runs ended in each outcome (outcomes that occurred, in code order)."""
        codes, counts = np.unique(self.outcome[self.outcome != NOT_SCREENED], return_counts=True)
        return {SCREEN_OUTCOMES[c]: n for c, n in zip(codes.tolist(), counts.tolist(), strict=True)}

    def describe_counts(self) -> str:
        """``"12 both, 3 destabilised, ..."`` over every screened run."""
        return describe_counts(self.counts())

    def of_start(self, i: int) -> dict[str, Any]:
        """Start ``i``'s outcomes, peaks, settling times, ZMP ranges and verdict.

        A settling time of None: the run never settled (or was not screened).

        Parameters
        ----------
        i : int
            Start index (a row of the result).
        """
        return {
            "outcomes": self.outcomes_of(i),
            "peak_torque_nm": self.peak_torque_nm[i].tolist(),
            "settling_time_s": [None if math.isnan(v) else v for v in self.settling_time_s[i].tolist()],
            "zmp_range_m": np.stack([self.zmp_min_m[i], self.zmp_max_m[i]], axis=-1).tolist(),
            "passed": bool(self.passed[i]),
        }

    def summary(self, chosen: int, lowest: int, lowest_J: float) -> dict[str, Any]:
        """The verdict on the chosen start and on the lowest-J start, for ``--json``.

        Parameters
        ----------
        chosen : int
            Index of the start selection chose.
        lowest : int
            Index of the start with the lowest J, screened or not.
        lowest_J : float
            That start's J.
        """
        sc = self.config
        return {
            "initial_conditions_deg": sc.initial_conditions,
            "accept": list(sc.accept),
            "rule": sc.rule,
            "accepted_failures": sc.accepted_failures,
            "max_peak_torque_nm": sc.max_peak_torque_nm,
            "screened": int(np.sum(self.outcome[:, 0] != NOT_SCREENED)),
            "passed": int(self.passed.sum()),
            "counts": self.counts(),
            "chosen": self.of_start(chosen),
            "lowest_J": {"start": lowest, "J": lowest_J, **self.of_start(lowest)},
        }

    def write_h5(self, group: Any) -> None:
        """Store every start's runs as ``group/screen``.

        Parameters
        ----------
        group : h5py.Group
            The parent group (the synthesis artefact's ``starts``).
        """
        sc = self.config
        scr = group.create_group("screen")
        scr.attrs["description"] = (
            "each feasible, stable start's gains on the nonlinear plant from each initial condition "
            "(columns); outcome codes index outcome_names, -1 = not screened"
        )
        scr.attrs["outcome_names"] = ",".join(SCREEN_OUTCOMES)
        scr.attrs["initial_conditions_deg"] = np.array(sc.initial_conditions)
        scr.attrs["accept"] = ",".join(sc.accept)
        scr.attrs["rule"] = sc.rule
        scr.attrs["accepted_failures"] = ",".join(sc.accepted_failures)
        for name in ("outcome", "peak_torque_nm", "settling_time_s", "zmp_min_m", "zmp_max_m", "passed"):
            scr[name] = getattr(self, name)
        # the codes' names on the coded array itself, as viability's /outcome carries them
        scr["outcome"].attrs["names"] = json.dumps(list(SCREEN_OUTCOMES))
        scr["outcome"].attrs["not_screened"] = NOT_SCREENED
        for name, unit in (("peak_torque_nm", "Nm"), ("settling_time_s", "s"), ("zmp_min_m", "m"), ("zmp_max_m", "m")):
            scr[name].attrs["units"] = unit


def describe_counts(counts: dict[str, int]) -> str:
    """``"12 both, 3 destabilised, ..."`` from outcome counts.

    Parameters
    ----------
    counts : dict of str to int
        Number of runs per outcome name, in the order to show.
    """
    return ", ".join(f"{n} {name}" for name, n in counts.items()) or "no start was feasible and stable"


def check_screen(model: Model, cfg: ScreenConfig) -> None:
    """Every initial condition of the screen must have a balanced ankle (checked before any start runs).

    Parameters
    ----------
    model : Model
        The plant model.
    cfg : ScreenConfig
        The screen's initial conditions.
    """
    X0 = initial_states(model, np.array(cfg.knee_deg), np.array(cfg.hip_deg))
    for k, h, q1 in zip(cfg.knee_deg, cfg.hip_deg, X0[:, 0], strict=True):
        if math.isnan(q1):
            raise ConfigError(f"screen: knee {k:g} deg, hip {h:g} deg has no balanced ankle angle (Eq. 21)")


def screen_starts(model: Model, problem: Problem, starts: Sequence[StartResult], cfg: ScreenConfig) -> ScreenResult:
    """Run every feasible, stable start's gains on the nonlinear plant (see :class:`ScreenConfig`).

    Parameters
    ----------
    model : Model
        The plant model (the controllers use it too).
    problem : MBCProblem or LQRProblem
        Turns a start's decision vector into its controller.
    starts : sequence of StartResult
        The multistart's results.
    cfg : ScreenConfig
        Initial conditions, plant, thresholds and what passes.
    """
    check_screen(model, cfg)
    knee, hip = np.array(cfg.knee_deg), np.array(cfg.hip_deg)
    vcfg = ViabilityConfig(duration_s=cfg.duration_s, plant=cfg.plant, thresholds=cfg.thresholds)
    n, m = len(starts), knee.size
    outcome = np.full((n, m), NOT_SCREENED, dtype=np.int8)
    fields = {k: np.full((n, m), np.nan) for k in ("peak_torque_nm", "settling_time_s", "zmp_min_m", "zmp_max_m")}
    passed = np.zeros(n, dtype=bool)
    for s in starts:
        if not s.feasible:
            continue
        cells = compute_cells(model, controller_of(model, problem, s.x), vcfg, knee, hip)
        outcome[s.index] = cells["outcome"]
        for name, v in fields.items():
            v[s.index] = cells[name]
        ok = bool(verdict.accepts(cells["outcome"], cfg.accept).all())
        if cfg.max_peak_torque_nm is not None:
            ok = ok and bool(np.all(cells["peak_torque_nm"] <= cfg.max_peak_torque_nm))
        passed[s.index] = ok
    return ScreenResult(outcome=outcome, passed=passed, config=cfg, **fields)


def make_screen(model: Model, cfg: ScreenConfig) -> ScreenFn:
    """The screen as the callable :func:`~orthosis_cli.control.synthesis.synthesize` takes.

    The initial conditions are checked here, before any start runs.

    Parameters
    ----------
    model : Model
        The plant model.
    cfg : ScreenConfig
        What the screen runs and accepts.
    """
    check_screen(model, cfg)

    def screen(problem: Problem, starts: list[StartResult]) -> ScreenResult:
        return screen_starts(model, problem, starts, cfg)

    return screen
