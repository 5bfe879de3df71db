r"""One judge of a compiled run, and the outcome codes of every map, defined once.

Every campaign (a viability map, a robustness run, a design's objective, the savable map beside
them) asks the same questions of a row of :func:`~orthosis_cli.sim.kernel.run_cells`: did the knee
hyperextend, did the ZMP leave the support region, did a joint pass the destabilisation threshold,
did the run end inside the settling band, and what was its peak torque.  :func:`judge` answers them
from the row's columns by name (:data:`~orthosis_cli.sim.kernel.CELL_FIELDS`), so a failure rule is
changed here and nowhere else.  :data:`SUCCESS_OUTCOMES` is the one rule of which outcome is free of
failure (``viable``: a ZMP exit is a failure); a check that passes more (the synthesis screen's
``accept``) says so with :func:`rule_of` and :func:`accepted_failures`.

Outcome codes (stored in every map's ``/outcome``; their names in its ``names`` attribute):

=====  ===========================  ===========================================================
code   viability (:class:`Outcome`)  savable (:class:`SavableOutcome`)
=====  ===========================  ===========================================================
0      viable                       savable: some torque history stands it up
1      knee_hyperextension          infeasible: the solver found none
2      zmp_exit                     undecided: the solver stopped without a verdict
3      both (1 and 2)               unverified: an optimum the replay rejected
4      destabilised                 (unused)
5      no_balanced_ic               no_balanced_ic
6      speed_limit                  (unused)
=====  ===========================  ===========================================================

``speed_limit`` is judged only where a campaign sets a speed limit (a viability map's
``judging.speed_limit_deg_s``): a run free of every other failure whose knee or hip was faster than
the limit, which a device with a speed fault stops.  A run that also failed otherwise keeps that
failure's code.

``no_balanced_ic`` (Eq. 21 has no admissible ankle angle) has the same code in both, so that a
figure or a comparison of two maps leaves out the same cells; :data:`NOT_DONE` marks a cell of a
partial map that has not run yet.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.sim import kernel
from orthosis_cli.sim.metrics import MetricThresholds

Array = NDArray[Any]


class Outcome(enum.IntEnum):
    """A viability cell's outcome (Sect. 4.2); a destabilised cell is that whatever else happened."""

    VIABLE = 0
    KNEE_HYPEREXTENSION = 1
    ZMP_EXIT = 2
    BOTH = 3
    DESTABILISED = 4
    NO_BALANCED_IC = 5
    SPEED_LIMIT = 6


class SavableOutcome(enum.IntEnum):
    """A savable cell's outcome (``orthosis savable``); code 4 is unused, so that ``no_balanced_ic`` is 5 in both."""

    SAVABLE = 0
    INFEASIBLE = 1
    UNDECIDED = 2
    UNVERIFIED = 3
    NO_BALANCED_IC = 5


#: a cell of a partial map that has not run yet
NOT_DONE = -1
#: the code of a start with no balanced ankle, in every map
NO_IC = int(Outcome.NO_BALANCED_IC)


def names(codes: type[enum.IntEnum]) -> tuple[str, ...]:
    """The lower-case names of an outcome table by code, ``""`` for an unused code.

    Parameters
    ----------
    codes : IntEnum class
        :class:`Outcome` or :class:`SavableOutcome`.
    """
    top = max(int(c) for c in codes)
    by_code = {int(c): c.name.lower() for c in codes}
    return tuple(by_code.get(k, "") for k in range(top + 1))


#: viability outcome names by code (the ``names`` attribute of a map's ``/outcome``)
OUTCOME_NAMES = names(Outcome)
#: savable outcome names by code
SAVABLE_OUTCOME_NAMES = names(SavableOutcome)
#: the failures of a viability map: a code that is neither viable nor a missing start
FAILURES = (Outcome.KNEE_HYPEREXTENSION, Outcome.ZMP_EXIT, Outcome.BOTH, Outcome.DESTABILISED, Outcome.SPEED_LIMIT)
#: the one rule of what a run must end in to be free of failure, in every campaign: ``viable`` alone.  A ZMP
#: exit (the ZMP leaving the support region) is a failure, as in Sect. 4.2: a viability map's cell is then not
#: viable, a robustness task does not succeed, a design's cell does not count.  Robustness and a design also
#: ask that the run ends settled (:attr:`Verdict.success`), a design that it stays within the torque limit.
SUCCESS_OUTCOMES: tuple[str, ...] = (OUTCOME_NAMES[Outcome.VIABLE],)


def accepts(codes: Array, accept: Sequence[str]) -> Array:
    """Whether each :class:`Outcome` code is one of the outcome names ``accept``.

    With ``accept`` = :data:`SUCCESS_OUTCOMES` this is the common rule: for any verdict ``v``,
    ``accepts(v.codes(), SUCCESS_OUTCOMES)`` is ``v.viable``.

    Parameters
    ----------
    codes : ndarray
        Outcome codes.
    accept : sequence of str
        Outcome names (:data:`OUTCOME_NAMES`).
    """
    return np.isin(codes, [OUTCOME_NAMES.index(a) for a in accept])


def accepted_failures(accept: Sequence[str]) -> tuple[str, ...]:
    """The outcome names among ``accept`` that the common rule counts as failures, in code order.

    Parameters
    ----------
    accept : sequence of str
        Outcome names.
    """
    return tuple(OUTCOME_NAMES[c] for c in FAILURES if OUTCOME_NAMES[c] in accept)


def rule_of(accept: Sequence[str]) -> str:
    """``"common"`` when ``accept`` is :data:`SUCCESS_OUTCOMES`; ``"looser"`` when it also passes failures.

    ``"other"``: it passes failures but not ``viable`` itself.

    Parameters
    ----------
    accept : sequence of str
        Outcome names.
    """
    if not accepted_failures(accept):
        return "common" if set(accept) == set(SUCCESS_OUTCOMES) else "other"
    return "looser" if set(SUCCESS_OUTCOMES) <= set(accept) else "other"


_F = {name: i for i, name in enumerate(kernel.CELL_FIELDS)}


def column(raw: Array, name: str) -> Array:
    """One column of kernel result rows, by its name in :data:`~orthosis_cli.sim.kernel.CELL_FIELDS`.

    Parameters
    ----------
    raw : ndarray
        ``run_cells`` rows (n, N_FIELDS).
    name : str
        The column's name.
    """
    return np.asarray(raw[:, _F[name]])


@dataclass(frozen=True)
class Verdict:
    """Each run's failures, whether it ended settled, its peak actuator torque (Eq. 26) and joint speed."""

    hyperextended: Array
    zmp_exit: Array
    destabilised: Array
    settled: Array
    peak_torque_nm: Array
    #: the knee's and hip's peak speed, deg/s
    peak_speed_deg_s: Array
    #: faster than the campaign's speed limit (all False where it sets none)
    over_speed: Array

    @property
    def viable(self) -> Array:
        """No failure: neither hyperextended, nor a ZMP exit, nor destabilised (Sect. 4.2), nor over the speed limit."""
        return np.asarray(~(self.hyperextended | self.zmp_exit | self.destabilised | self.over_speed))

    @property
    def success(self) -> Array:
        """Viable and ending inside the settling band (what a robustness run and a design count)."""
        return np.asarray(self.viable & self.settled)

    def codes(self) -> Array:
        """Each run's :class:`Outcome` code (int8)."""
        h, z = self.hyperextended, self.zmp_exit
        code = np.where(h & z, Outcome.BOTH, np.where(h, Outcome.KNEE_HYPEREXTENSION, np.where(z, Outcome.ZMP_EXIT, 0)))
        code = np.where((code == 0) & self.over_speed, Outcome.SPEED_LIMIT, code)
        return np.where(self.destabilised, Outcome.DESTABILISED, code).astype(np.int8)


@dataclass(frozen=True)
class Limits:
    """The thresholds of Sect. 4.2 in the kernel's units (rad): what :func:`judge` compares against.

    ``speed_rad_s``: the knee's and hip's speed limit, infinite where the campaign judges none.
    """

    hyper_rad: float
    destab_rad: float
    band_rad: float
    speed_rad_s: float = math.inf

    @classmethod
    def of(cls, thresholds: MetricThresholds, speed_limit_deg_s: float | None = None) -> Limits:
        """The limits of a config's thresholds (deg) and speed limit (deg/s, None: none).

        Parameters
        ----------
        thresholds : MetricThresholds
            Hyperextension, destabilisation and settling band, deg.
        speed_limit_deg_s : float, optional
            A run whose knee or hip is faster fails (``speed_limit``).
        """
        return cls(
            math.radians(thresholds.hyperextension_deg),
            math.radians(thresholds.destabilised_deg),
            math.radians(thresholds.settle_band_deg),
            math.inf if speed_limit_deg_s is None else math.radians(speed_limit_deg_s),
        )


def judge(raw: Array, limits: Limits) -> Verdict:
    """The verdict on kernel result rows.

    * hyperextended: the knee's largest angle at or beyond ``hyper_rad``;
    * ZMP exit: some sample outside the support region (the kernel counts them);
    * destabilised: some joint more than ``destab_rad`` from upright;
    * settled: every joint within ``band_rad`` of upright at the last sample;
    * over the speed limit: the knee or the hip faster than ``speed_rad_s`` at some sample.

    Parameters
    ----------
    raw : ndarray
        ``run_cells`` rows (n, N_FIELDS).
    limits : Limits
        The thresholds, rad.
    """
    return Verdict(
        hyperextended=column(raw, "max_knee_rad") >= limits.hyper_rad,
        zmp_exit=column(raw, "n_outside_support") > 0,
        destabilised=column(raw, "max_dev_rad") > limits.destab_rad,
        settled=column(raw, "final_dev_rad") <= limits.band_rad,
        peak_torque_nm=np.maximum(column(raw, "peak_torque_knee_nm"), column(raw, "peak_torque_hip_nm")),
        peak_speed_deg_s=np.degrees(column(raw, "peak_speed_rad_s")),
        over_speed=column(raw, "peak_speed_rad_s") > limits.speed_rad_s,
    )
