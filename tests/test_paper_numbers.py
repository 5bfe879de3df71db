"""Numbers the paper derives, recomputed by the model code and compared with the paper.

The paper's printed values below are the comparison data; nothing in the package
reads them.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from orthosis_cli.api import load_model
from orthosis_cli.config import load
from orthosis_cli.control.controllers import MBCGains, MomentumController, mbc_basis
from orthosis_cli.control.linearize import nullspace_ratios, table7
from orthosis_cli.control.objective import ObjectiveConfig, objective_terms
from orthosis_cli.identify.assemble import assemble
from orthosis_cli.identify.params import AnkleParams, AssembleConfig, ShankParams, ThighTorsoParams, read_params
from orthosis_cli.model import Model

EQ22 = MBCGains(k_h0=-25.8, k_h1=-0.38, k_h2=1.9, k_k0=-13.2, k_k1=0.0, k_k2=1.1, k_h=2.8, k_k=19.4)
# half a unit in the last printed digit of each Eq. 22 gain
EQ22_ROUNDING = np.array([0.05, 0.005, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05])

TABLE6 = [
    2.8450,
    0.8568,
    2.5714,
    0.7428,
    1.1799,
    0.3299,
    0.0176,
    0.0266,
    0.2652,
    0.2228,
    0.6882,
    0.6038,
    0.1615,
    -0.3126,
]

# Table 7: entry -> (constant, {gain: multiplier})
TABLE7 = {
    "k11": (-1351, {"k_k1": 1403, "k_h1": -2485, "k_h": -38.44}),
    "k12": (678.4, {"k_k1": 797.8, "k_h1": -1413, "k_k": 21.7}),
    "k13": (213.4, {"k_k1": 250.9, "k_h1": -444.5}),
    "k21": (2814, {"k_k1": -3295, "k_h1": 5355, "k_h": 82.84}),
    "k22": (-1413, {"k_k1": -1874, "k_h1": 3046, "k_k": -50.97}),
    "k23": (-444.5, {"k_k1": -589.4, "k_h1": 958.0}),
    "k31": (-1589, {"k_k1": 2619, "k_h1": -3295, "k_h": -50.97}),
    "k32": (797.8, {"k_k1": 1490, "k_h1": -1874, "k_k": 40.52}),
    "k33": (250.9, {"k_k1": 468.6, "k_h1": -589.4}),
    "d11": (-0.4074, {"k_k0": 106.1, "k_k2": 1403, "k_h0": -188.0, "k_h2": -2485}),
    "d12": (26.45, {"k_k0": 63.12, "k_k2": 797.8, "k_h0": -111.8, "k_h2": -1413}),
    "d13": (-13.1, {"k_k0": 22.55, "k_k2": 250.9, "k_h0": -39.94, "k_h2": -444.5}),
    "d21": (0.8486, {"k_k0": -249.3, "k_k2": -3295, "k_h0": 405.2, "k_h2": 5355}),
    "d22": (-57.01, {"k_k0": -148.2, "k_k2": -1874.0, "k_h0": 240.9, "k_h2": 3046}),
    "d23": (30.77, {"k_k0": -52.96, "k_k2": -589.4, "k_h0": 86.08, "k_h2": 958.0}),
    "d31": (-0.491, {"k_k0": 198.2, "k_k2": 2619, "k_h0": -249.3, "k_h2": -3295}),
    "d32": (35.08, {"k_k0": 117.8, "k_k2": 1490, "k_h0": -148.2, "k_h2": -1874}),
    "d33": (-24.47, {"k_k0": 42.1, "k_k2": 468.6, "k_h0": -52.96, "k_h2": -589.4}),
}


def _assembled(paper_dir: Path) -> Model:
    return assemble(
        read_params(ShankParams, paper_dir / "shank.yaml"),
        read_params(ThighTorsoParams, paper_dir / "thigh_torso.yaml"),
        read_params(AnkleParams, paper_dir / "ankle.yaml"),
        load(AssembleConfig, paper_dir / "assemble.yaml"),
    )


def test_table6_follows_from_tables_4_and_5_by_eq11(paper_dir: Path) -> None:
    phi = _assembled(paper_dir).phi_full
    np.testing.assert_allclose(phi, TABLE6, rtol=5e-4)


def test_eq16_coefficients_come_out_of_the_model(model: Model) -> None:
    P0, Pk, _, Dk = mbc_basis(model)
    # dL'/dq: multipliers of k_h1 in Eq. 16 -> 65, 37, 12
    np.testing.assert_allclose(Pk[1, 0], [65, 37, 12], atol=0.5)
    # gravity compensation: the constants -37, -37, -12 (knee row) and -12 (hip row)
    np.testing.assert_allclose(P0[0], [-37, -37, -12], atol=0.5)
    np.testing.assert_allclose(P0[1], [-12, -12, -12], atol=0.5)
    # dL/dqdot: multipliers of k_h0 -> 4.9, 2.9, 1.0; dL''/dqdot: of k_h2 -> 65, 37, 12
    np.testing.assert_allclose(Dk[0, 0], [4.9, 2.9, 1.0], atol=0.05)
    np.testing.assert_allclose(Dk[2, 0], [65, 37, 12], atol=0.5)


def test_appendix1_nullspace_ratios_to_four_digits(model: Model) -> None:
    r2, r3 = nullspace_ratios(model)
    assert round(r2, 4) == -2.3243
    assert round(r3, 4) == 1.7993


# d31's printed constant implies an ankle damping of 0.0227 Nm s/rad, while d11 and d21 (which multiply the
# same damping by other entries of M^-1) both imply 0.0221: the paper is inconsistent with itself there by
# 2.6%, so that one constant is checked to 3%.
TABLE7_CONSTANT_REL = {"d31": 0.03}


@pytest.mark.parametrize("entry", sorted(TABLE7))
def test_table7_coefficients_within_one_percent_in_paper_mode(model: Model, entry: str) -> None:
    constant, multipliers = TABLE7[entry]
    ours = table7(model, friction_mode="paper")[entry]
    assert ours["constant"] == pytest.approx(constant, rel=TABLE7_CONSTANT_REL.get(entry, 0.01))
    assert set(ours) - {"constant"} == set(multipliers)
    for gain, value in multipliers.items():
        assert ours[gain] == pytest.approx(value, rel=0.01), gain


def test_table7_ankle_damping_implied_by_d11_and_d21_is_the_mean_of_dap_and_dad(model: Model) -> None:
    minv = np.linalg.inv(model.mass_matrix(np.array([math.pi / 2, 0, 0])))
    mean = 0.5 * (
        model.params.friction.ankle_plantar_damping_nm_s_per_rad
        + model.params.friction.ankle_dorsi_damping_nm_s_per_rad
    )
    assert -TABLE7["d11"][0] / minv[0, 0] == pytest.approx(mean, rel=2e-3)
    assert -TABLE7["d21"][0] / minv[1, 0] == pytest.approx(mean, rel=2e-3)
    assert -TABLE7["d31"][0] / minv[2, 0] != pytest.approx(mean, rel=2e-2)


def test_table7_viscous_constants_differ_from_the_paper(model: Model) -> None:
    """The default (physical) mode uses d_k, d_h: Table 7's d_i2, d_i3 constants are not reproduced."""
    ours = table7(model, friction_mode="viscous")
    assert ours["d22"]["constant"] != pytest.approx(TABLE7["d22"][0], rel=0.1)
    # the gain multipliers do not depend on friction
    assert ours["d22"]["k_h2"] == pytest.approx(TABLE7["d22"][1]["k_h2"], rel=0.01)


def test_eq23_is_eq16_at_eq22_within_gain_rounding(model: Model) -> None:
    eq23_P = np.array([[58, 51, 16], [11, -8.1, 11]])
    eq23_D = np.array([[5.0, 6.1, 5.1], [-8.9, -3.4, 0.58]])
    P, D = MomentumController(model, EQ22).jacobians()
    _, Pk, _, Dk = mbc_basis(model)
    # P and D are affine in the gains: bound the effect of rounding each printed gain
    P_bound = np.tensordot(EQ22_ROUNDING, np.abs(Pk), 1) + 0.5
    D_bound = np.tensordot(EQ22_ROUNDING, np.abs(Dk), 1) + 0.05
    assert np.all(np.abs(-P - eq23_P) <= P_bound)
    assert np.all(np.abs(-D - eq23_D) <= D_bound)


def test_crouched_initial_condition_of_sect41_is_balanced(model: Model) -> None:
    q = np.radians([90 + 4.0, -23.6, 54.0])
    # Eq. 21 residual, relative to the size of its terms
    assert abs(float(model.balance_residual(q))) < 2e-3 * model.phi[0]
    ankle = math.degrees(float(model.balanced_ankle(q[1], q[2]))) - 90
    assert ankle == pytest.approx(4.0, abs=0.05)


def test_ankle_zero_moment_angle_and_upright_stiffness(model: Model) -> None:
    # Appendix 2's constants require 138.0 Nm/rad at upright (notes): the zero-moment angle of Eq. 8
    assert model.ankle.theta_star == pytest.approx(-0.07595, abs=5e-5)
    assert model.ankle.upright_stiffness == pytest.approx(138.0, rel=2e-3)
    assert float(model.ankle_torque(math.pi / 2)) == pytest.approx(0.0, abs=1e-12)
    # dorsiflexion (q1 > pi/2) is resisted
    assert float(model.ankle_torque(math.pi / 2 + 0.05)) < 0


def test_objective_on_the_papers_eigenvalues_is_about_four() -> None:
    eig = [-49.60, -44.12, -35.88, -2.792, -2.786 + 0.2052j, -2.786 - 0.2052j]
    terms = objective_terms(eig, np.zeros((2, 3)), np.zeros((2, 3)), ObjectiveConfig())
    assert pytest.approx(10 / 2.786 + 2 * 0.2052, rel=1e-9) == terms.J
    assert pytest.approx(4.0, abs=0.01) == terms.J


def test_assembled_model_and_typed_table6_agree_on_every_derived_number(paper_dir: Path) -> None:
    a = _assembled(paper_dir)
    b = load_model(paper_dir / "model.yaml")
    np.testing.assert_allclose(nullspace_ratios(a), nullspace_ratios(b), rtol=1e-3)
