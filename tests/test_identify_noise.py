"""Noise sweep: estimates degrade gracefully (about in proportion) as the sensor noise grows."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from orthosis_cli.identify import sweep, synthetic
from orthosis_cli.model import Model

SCALES = (0.5, 1.0, 4.0)


@pytest.fixture(scope="module")
def rows(model: Model) -> list[sweep.SweepRow]:
    exps = synthetic.SyntheticConfig()
    # one 30 s excitation period keeps the test short; the full sweep is python -m orthosis_cli.identify.sweep
    exps = dataclasses.replace(exps, thigh_torso=dataclasses.replace(exps.thigh_torso, periods=1))
    return sweep.run(model, SCALES, seeds=(1, 2), experiments=exps)


def _mean_worst(rows: list[sweep.SweepRow], scale: float, names: tuple[str, ...]) -> float:
    worst = sweep.worst_by_scale(rows)[scale]
    return float(np.mean([worst[n] for n in names]))


GROUPS = {
    "ankle": ("k_p_nm_per_rad", "k_d_nm_per_rad", "theta_p_rad", "theta_d_rad", "theta_0_rad", "beta_rad"),
    "thigh-torso inertial": (
        "thigh_mass_moment_kg_m",
        "thigh_inertia_kg_m2",
        "trunk_mass_moment_kg_m",
        "trunk_inertia_kg_m2",
    ),
    "thigh-torso friction": (
        "knee_viscous_nm_s_per_rad",
        "hip_viscous_nm_s_per_rad",
        "knee_coulomb_nm",
        "hip_coulomb_nm",
        "knee_bias_nm",
        "hip_bias_nm",
    ),
    "shank": ("inertia_kg_m2", "plantar_damping_nm_s_per_rad", "dorsi_damping_nm_s_per_rad"),
}


#: how much worse the error may get for 4x the noise.  Linear groups: about 4x plus the noise-free
#: floor.  The shank's damping is estimated from a noisy second derivative (errors in variables),
#: whose bias grows with the noise variance: at worst 16x, no cliff.
GROWTH = {"ankle": 6.0, "thigh-torso inertial": 6.0, "thigh-torso friction": 6.0, "shank": 16.0}


@pytest.mark.parametrize("group", list(GROUPS))
def test_errors_grow_with_noise_but_do_not_blow_up(rows: list[sweep.SweepRow], group: str) -> None:
    e = [_mean_worst(rows, s, GROUPS[group]) for s in SCALES]
    assert e[0] < e[2], e
    assert e[1] < e[2], e
    assert e[2] < GROWTH[group] * e[1], e


def test_rms_errors_scale_with_the_noise(rows: list[sweep.SweepRow]) -> None:
    for key in ("ankle", "knee", "hip", "shank"):
        r = {s: np.median([row.rms[key] for row in rows if row.scale == s]) for s in SCALES}
        assert 2.5 < r[4.0] / r[1.0] < 5.0, (key, r)
        assert 1.5 < r[1.0] / r[0.5] < 2.5, (key, r)
