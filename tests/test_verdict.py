"""The one judge of a kernel row and the outcome tables every map stores."""

from __future__ import annotations

import math

import numpy as np

from orthosis_cli.sim import kernel, verdict
from orthosis_cli.sim.metrics import MetricThresholds

LIMITS = verdict.Limits.of(MetricThresholds())


def _rows(**cols: list[float]) -> np.ndarray:
    n = len(next(iter(cols.values())))
    raw = np.zeros((n, kernel.N_FIELDS))
    for name, values in cols.items():
        raw[:, kernel.CELL_FIELDS.index(name)] = values
    return raw


def test_the_stored_outcome_names_are_those_every_map_has_always_written() -> None:
    # codes 0-5 as every map has written them; 6 came with the speed limit, which no map judges by default
    assert verdict.OUTCOME_NAMES == (
        "viable",
        "knee_hyperextension",
        "zmp_exit",
        "both",
        "destabilised",
        "no_balanced_ic",
        "speed_limit",
    )
    assert verdict.SAVABLE_OUTCOME_NAMES == ("savable", "infeasible", "undecided", "unverified", "", "no_balanced_ic")


def test_a_start_with_no_balanced_ankle_has_one_code_in_every_map() -> None:
    assert int(verdict.Outcome.NO_BALANCED_IC) == int(verdict.SavableOutcome.NO_BALANCED_IC) == verdict.NO_IC


def test_each_failure_is_judged_from_its_own_column_and_destabilised_wins() -> None:
    hyper, band = math.radians(2.0), math.radians(2.0)
    raw = _rows(
        max_knee_rad=[0.0, hyper, 0.0, hyper, hyper],
        n_outside_support=[0, 0, 3, 1, 0],
        max_dev_rad=[0.5, 0.5, 0.5, 0.5, math.radians(95.0) + 1e-9],
        final_dev_rad=[band, 0.0, 0.0, 0.0, 2.0],
        peak_torque_knee_nm=[1.0, 9.0, 2.0, 3.0, 4.0],
        peak_torque_hip_nm=[5.0, 2.0, 2.0, 7.0, 1.0],
    )
    v = verdict.judge(raw, LIMITS)
    assert v.codes().tolist() == [
        verdict.Outcome.VIABLE,
        verdict.Outcome.KNEE_HYPEREXTENSION,
        verdict.Outcome.ZMP_EXIT,
        verdict.Outcome.BOTH,
        verdict.Outcome.DESTABILISED,
    ]
    assert v.success.tolist() == [True, False, False, False, False]  # the band's edge counts as settled
    assert v.peak_torque_nm.tolist() == [5.0, 9.0, 2.0, 7.0, 4.0]


def test_a_viable_run_that_ends_outside_the_band_is_no_success() -> None:
    raw = _rows(final_dev_rad=[math.radians(2.0) + 1e-9])
    v = verdict.judge(raw, LIMITS)
    assert v.viable.tolist() == [True] and v.success.tolist() == [False]


def test_one_rule_makes_a_zmp_exit_a_failure_and_names_an_accept_that_passes_more() -> None:
    raw = _rows(n_outside_support=[0, 3], final_dev_rad=[0.0, 0.0])
    v = verdict.judge(raw, LIMITS)
    assert verdict.SUCCESS_OUTCOMES == ("viable",)
    # the common rule on outcome codes is the verdict's own viable: a ZMP exit fails it
    assert verdict.accepts(v.codes(), verdict.SUCCESS_OUTCOMES).tolist() == v.viable.tolist() == [True, False]
    assert v.success.tolist() == [True, False]
    assert verdict.rule_of(("viable",)) == "common" and verdict.accepted_failures(("viable",)) == ()
    assert verdict.rule_of(("viable", "zmp_exit")) == "looser"
    assert verdict.accepted_failures(("zmp_exit", "viable", "both")) == ("zmp_exit", "both")
    assert verdict.rule_of(("zmp_exit",)) == "other"


def test_a_speed_limit_fails_only_runs_free_of_every_other_failure_and_only_when_set() -> None:
    hyper = math.radians(2.0)
    fast = math.radians(500.0)
    raw = _rows(
        max_knee_rad=[0.0, 0.0, hyper],
        peak_speed_rad_s=[math.radians(470.0), fast, fast],
        max_dev_rad=[0.5, 0.5, 0.5],
    )
    unset = verdict.judge(raw, LIMITS)
    assert unset.codes().tolist() == [
        verdict.Outcome.VIABLE,
        verdict.Outcome.VIABLE,
        verdict.Outcome.KNEE_HYPEREXTENSION,
    ]
    assert np.allclose(unset.peak_speed_deg_s, [470.0, 500.0, 500.0])
    limited = verdict.judge(raw, verdict.Limits.of(MetricThresholds(), speed_limit_deg_s=480.0))
    assert limited.codes().tolist() == [
        verdict.Outcome.VIABLE,
        verdict.Outcome.SPEED_LIMIT,
        verdict.Outcome.KNEE_HYPEREXTENSION,
    ]
    assert limited.viable.tolist() == [True, False, False]
