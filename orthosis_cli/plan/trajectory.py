"""The optimal stand-up of one start: savable's problem with back-off margins, tight first.

A least-effort optimum rides its constraints: the knee at its threshold, the ZMP at the heel, the end
state at the band's edge; a tracked copy of it spills over.  So the problem is solved with margins
(:class:`~orthosis_cli.plan.config.MarginLevel`): the knee, ZMP and final-band constraints shrink
and the torque bound drops by the level's back-offs.  The levels are tried in the config's order,
tight first, each from savable's cold guess.  A level *has a plan* when IPOPT finds an optimum and the
replay (:func:`orthosis_cli.savable.replay.replay`, on the exact thresholds) confirms it; the plan is
that of the tightest level that has one.  Each level's margins are no larger than the one's before
(the config says so), so each level's feasible region contains the regions of the levels before it:
when the tightest level has no plan, the loosest is tried next (no plan there: none anywhere, in two
solves), and then the levels between are bisected.  With five levels that is at most four solves.
(IPOPT's verdicts are local, so the nesting is what makes the bisection sound, not a proof that a
skipped level has no plan.)  Every attempt is recorded, in the order tried.

The transcription, its dynamics (:meth:`Plant.accel <orthosis_cli.model.plant.Plant.accel>` on CasADi
symbols) and the replay are savable's own: there is no second copy of the problem.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.errors import ConfigError, SynthesisError
from orthosis_cli.model import Model
from orthosis_cli.plan.config import PlanConfig
from orthosis_cli.savable.refine import refine
from orthosis_cli.savable.replay import ReplayResult, replay
from orthosis_cli.savable.transcription import Solution, Transcription

Array = NDArray[Any]


def start_state(
    model: Model, knee_deg: float, hip_deg: float, ankle_deg: float | None = None, *, option: str = "--initial-deg"
) -> Array:
    """The start at rest, ``[q1, q2, q3, 0, 0, 0]`` (rad), from angles relative to upright in degrees.

    ``ankle_deg`` None solves Eq. 21 for the balanced ankle (:class:`~orthosis_cli.errors.ModelError`,
    exit 5, when the model has none in its range); a given ankle must lie in the model's
    ``assumptions.balanced_ankle_range_deg`` (:class:`~orthosis_cli.errors.ConfigError`, exit 2).

    Parameters
    ----------
    model : Model
        The model (its ankle range and Eq. 21).
    knee_deg, hip_deg : float
        Knee (flexion negative) and hip (flexion positive) angles, deg from upright.
    ankle_deg : float, optional
        The ankle angle, deg from upright (plantarflexion negative); None: the balanced one.
    option : str
        The option the angles came from, named in errors.
    """
    for name, v in (("ankle", ankle_deg), ("knee", knee_deg), ("hip", hip_deg)):
        if v is None:
            continue
        if not math.isfinite(v):
            raise ConfigError(f"{option}: the {name} angle must be a finite number of degrees, got {v!r}")
        if abs(v) > 360.0:
            raise ConfigError(f"{option}: the {name} angle must be within [-360, 360] deg of upright, got {v:g}")
    knee, hip = math.radians(knee_deg), math.radians(hip_deg)
    if ankle_deg is None:
        q1 = float(model.balanced_ankle(knee, hip))
    else:
        lo, hi = model.params.assumptions.balanced_ankle_range_deg
        if not lo <= ankle_deg <= hi:
            raise ConfigError(
                f"{option}: the ankle {ankle_deg:g} deg is outside the model's range [{lo:g}, {hi:g}] deg "
                "(assumptions.balanced_ankle_range_deg)"
            )
        q1 = math.pi / 2 + math.radians(ankle_deg)
    return np.array([q1, knee, hip, 0.0, 0.0, 0.0])


def check_start(
    model: Model, cfg: PlanConfig, x0: Array, option: str = "--initial-deg", source: str = "plan config"
) -> None:
    """Refuse a start no plan can leave (the knee beyond its threshold) and ZMP margins wider than the support.

    Parameters
    ----------
    model : Model
        The model (its support region, for the ZMP margins).
    cfg : PlanConfig
        Thresholds and margin levels.
    x0 : ndarray
        The start (6,).
    option : str
        The option the start came from, named in errors.
    source : str
        The config's file (or option), named in errors about its margins.
    """
    th = cfg.thresholds
    knee = math.degrees(float(x0[1]))
    loosest = cfg.margins[-1]
    if knee > th.hyperextension_deg - loosest.knee_deg:
        raise ConfigError(
            f"{option}: the knee {knee:g} deg is beyond the hyperextension threshold "
            f"({th.hyperextension_deg:g} deg less the loosest knee margin, {loosest.knee_deg:g} deg): "
            "no plan starts there"
        )
    a = model.params.assumptions
    width = a.support_toe_m - a.support_heel_m
    for i, level in enumerate(cfg.margins):
        if 2.0 * level.zmp_m >= width:
            raise ConfigError(
                f"{source}: margins[{i}].zmp_m: {level.zmp_m:g} m from each edge leaves none of the model's "
                f"support region ({a.support_heel_m:g}..{a.support_toe_m:g} m)"
            )


@dataclass(frozen=True)
class Attempt:
    """One margin level tried: IPOPT's status and effort, and whether the replay confirmed it."""

    level: int  # index into the config's margins (0: the tightest)
    status: str
    iterations: int
    seconds: float
    replay_passed: bool | None  # None: IPOPT found no optimum, nothing to replay
    replay_defect_deg: float | None = None  # the replay's largest interval-end angle error, deg
    refine_rounds: int = 0  # rounds of mesh refinement the kept optimum took (savable/refine.py)
    intervals: int = 0  # the kept optimum's intervals (the config's, or more after refinement)

    def as_dict(self) -> dict[str, Any]:
        """The attempt as plain values (``level`` counted from 1, as the command's output counts levels)."""
        return {
            "level": self.level + 1,
            "status": self.status,
            "iterations": self.iterations,
            "solve_seconds": self.seconds,
            "replay_passed": self.replay_passed,
            "replay_defect_deg": self.replay_defect_deg,
            "refine_rounds": self.refine_rounds,
            "intervals": self.intervals,
        }


@dataclass(frozen=True)
class Plan:
    """The plan of one start: the level it got, the optimum, its replay and every attempt."""

    x0: Array
    level: int  # index into the config's margins (0: the tightest)
    solution: Solution
    replay: ReplayResult
    attempts: tuple[Attempt, ...]
    build_seconds: float

    @property
    def iterations(self) -> int:
        """IPOPT's iterations over every attempt."""
        return sum(a.iterations for a in self.attempts)

    @property
    def solve_seconds(self) -> float:
        """IPOPT's seconds over every attempt."""
        return sum(a.seconds for a in self.attempts)

    @property
    def peak_torque_nm(self) -> float:
        """The plan's largest torque, Nm (its torques are linear between the boundaries)."""
        return float(np.abs(self.solution.u).max())


def plan(
    model: Model,
    cfg: PlanConfig,
    x0: Array,
    notify: Callable[[str], None] | None = None,
    transcription: Transcription | None = None,
    warm: Array | None = None,
) -> tuple[Plan, Transcription]:
    """Plan the stand-up from ``x0``: the tightest margin level (tight first, then bisected) with a confirmed optimum.

    Raises :class:`~orthosis_cli.errors.SynthesisError` (exit 6) when no level gives one, listing
    what each attempt ended with.

    Parameters
    ----------
    model : Model
        The plant model.
    cfg : PlanConfig
        Horizon, plant, thresholds, limit, transcription, solver, replay and the margin levels.
    x0 : ndarray
        The start (6,), at rest.
    notify : callable, optional
        A progress line per attempt.
    transcription : Transcription, optional
        One already built for ``model`` and ``cfg.savable()`` (building takes about a second).
    warm : ndarray, optional
        A decision vector for the last level (savable's own problem) when no level has an optimum yet:
        a savable map's optimum of this start
        (:meth:`~orthosis_cli.savable.transcription.Transcription.guess_from`); the cold guess is
        tried as well where it fails.

    Returns
    -------
    tuple
        The plan and the transcription its optimum solves: ``transcription`` (or the one built here), or a
        refined one when the replay rejected the optimum on the config's mesh
        (:func:`orthosis_cli.savable.refine.refine`, ``collocation.refine_rounds``).
    """
    import time

    say = notify or (lambda _: None)
    scfg = cfg.savable()
    t0 = time.perf_counter()
    tr = transcription if transcription is not None else Transcription(model, scfg)
    build = time.perf_counter() - t0
    attempts: list[Attempt] = []
    n = len(cfg.margins)
    found: dict[int, tuple[Solution, ReplayResult, Transcription]] = {}

    optima: dict[int, Solution] = {}  # every optimum found, a warm start for the next level

    def attempt(i: int) -> bool:
        level = cfg.margins[i]
        near = min(optima, key=lambda j: abs(j - i)) if optima else None
        # a savable optimum starts only the savable problem itself (the last level): as a start for a tight
        # level it led IPOPT through 861 slow iterations to "infeasible" on a start the cold guess plans
        w0 = optima[near].w if near is not None else (warm if i == n - 1 else None)
        # a warm start can mislead IPOPT, to no optimum or to one the replay rejects even refined: then the
        # cold guess as well (at knee -7.5, hip 20 deg level 2 warm from level 3 failed; cold it passes)
        iterations, seconds = 0, 0.0
        status, rep, kept, kept_tr, rounds = "other", None, None, tr, 0
        for w in [w0, None] if w0 is not None else [None]:
            sol = tr.solve(x0, w, margins=level.margins(), max_iter=None if i == n - 1 else cfg.solver.margin_max_iter)
            iterations += sol.iterations
            seconds += sol.seconds
            status = sol.status
            if not sol.succeeded:
                continue
            optima.setdefault(i, sol)  # on the config's mesh: a warm start for the other levels
            rep = replay(model, scfg, sol)
            kept, kept_tr, rounds = sol, tr, 0
            if not rep.passed:
                r = refine(tr, x0, sol, rep, margins=level.margins())
                iterations += r.iterations
                seconds += r.seconds
                kept, rep, kept_tr, rounds = r.solution, r.replay, r.transcription, r.rounds
            if rep.passed:
                break
        status = status if kept is None else kept.status
        passed = None if rep is None else rep.passed
        defect = None if rep is None else rep.max_defect_deg
        size = 0 if kept is None else kept.t.size - 1
        attempts.append(Attempt(i, status, iterations, seconds, passed, defect, rounds, size))
        verdict = "no optimum" if rep is None else ("replay verified" if rep.passed else "replay failed")
        if rounds:
            verdict += f" after {rounds} round{'s' if rounds > 1 else ''} of mesh refinement ({size} intervals)"
        say(
            f"plan: margin level {i + 1}/{n} (knee {level.knee_deg:g} deg, ZMP {level.zmp_m * 1e3:g} mm, "
            f"band {level.band_deg:g} deg, torque {level.torque_nm:g} Nm): {status}, {iterations} iterations, "
            f"{seconds:.1f} s; {verdict}"
        )
        if rep is not None and rep.passed and kept is not None:
            found[i] = (kept, rep, kept_tr)
            return True
        return False

    # tight first; then the loosest: if even that has no optimum, none has (the levels' regions are nested);
    # else bisect between the tightest level that failed and the loosest that has a plan.  An optimum the
    # replay rejects is no verdict on the looser back-offs (savable's own back-off is what makes its optima
    # pass the replay): then the levels between are tried from the loosest down, warm from that optimum
    hi = None
    if not attempt(0) and n > 1:
        if attempt(n - 1):
            hi = n - 1
        elif n - 1 in optima:
            hi = next((i for i in range(n - 2, 0, -1) if attempt(i)), None)
    if hi is not None:
        lo = 0
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if mid in found or attempt(mid):
                hi = mid
            else:
                lo = mid
    if found:
        best = min(found)
        sol, rep, sol_tr = found[best]
        return Plan(x0, best, sol, rep, tuple(attempts), build), sol_tr
    tried = "; ".join(
        f"level {a.level + 1}: {a.status}" + ("" if a.replay_passed is None else ", replay failed") for a in attempts
    )
    q = np.degrees(x0[:3] - np.array([math.pi / 2, 0.0, 0.0]))
    raise SynthesisError(
        f"no plan from the start (ankle {q[0]:.4g}, knee {q[1]:.4g}, hip {q[2]:.4g} deg) within "
        f"{cfg.torque_limit_nm:g} Nm at any margin level ({tried})"
    )
