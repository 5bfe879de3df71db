"""Validated model parameters, as typed in YAML (units in key names, SI inside).

The base parameters follow Table 6 of the paper: Phi_1..Phi_6 are the nominal
inertial combinations of Eq. 1, Phi_7..Phi_14 the non-nominal terms of Eq. 12.
``Assumptions`` holds what the paper does not give (shank mass, ankle height, the
support region, smoothing widths); every one is documented in
``configs/paper/model.yaml``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from orthosis_cli.config import FieldError, finite, non_negative, positive, require, within

# The physical range of every quantity of a model.  They are wide (a toddler's orthosis to an adult's
# exoskeleton, with margin) and exist so that a value no device can have (1e308, 1e-300) is refused
# with its key before it reaches the numerics, where it overflows the mass matrix instead.
#: a link from a toddler's shank to an adult's trunk: m
LENGTH_RANGE_M = (0.05, 3.0)
#: from the Moon's 1.6 to twice the Earth's, m/s^2: a centrifuge is not a use of this tool
GRAVITY_RANGE_M_PER_S2 = (1.0, 20.0)
#: a first moment m x + M L of Eq. 1 (Phi_1, Phi_3, Phi_5): up to 300 kg on 3 m, kg m
FIRST_MOMENT_MAX_KG_M = 1000.0
#: a moment of inertia about a joint (Phi_2, Phi_4, Phi_6): up to 300 kg at 3 m, kg m^2
INERTIA_MAX_KG_M2 = 3000.0
#: a joint's viscous damping, Nm s/rad: a locked joint is not a joint of this model
DAMPING_MAX_NM_S_PER_RAD = 1000.0
#: a joint's Coulomb friction or bias torque, Nm: above what any orthosis motor delivers
TORQUE_MAX_NM = 1000.0
#: the foot's stiffness, Nm/rad: a prosthetic or a human foot is below 1e4
STIFFNESS_MAX_NM_PER_RAD = 1.0e5
#: a segment's or a body's mass, kg
MASS_RANGE_KG = (0.01, 500.0)


@dataclass(frozen=True)
class Links:
    """Link lengths (Table 1)."""

    shank_length_m: float
    thigh_length_m: float
    trunk_length_m: float

    def __post_init__(self) -> None:
        for name in ("shank_length_m", "thigh_length_m", "trunk_length_m"):
            positive(getattr(self, name), name)
            within(getattr(self, name), name, *LENGTH_RANGE_M, "m")


@dataclass(frozen=True)
class Inertial:
    """Nominal base parameters Phi_1..Phi_6 (Table 6, Eq. 1)."""

    phi1_kg_m: float
    phi2_kg_m2: float
    phi3_kg_m: float
    phi4_kg_m2: float
    phi5_kg_m: float
    phi6_kg_m2: float

    def __post_init__(self) -> None:
        for name in ("phi1_kg_m", "phi3_kg_m", "phi5_kg_m"):
            finite(getattr(self, name), name)
            within(getattr(self, name), name, -FIRST_MOMENT_MAX_KG_M, FIRST_MOMENT_MAX_KG_M, "kg m")
        # Phi_2, Phi_4, Phi_6 are moments of inertia about a joint: strictly positive
        for name in ("phi2_kg_m2", "phi4_kg_m2", "phi6_kg_m2"):
            positive(getattr(self, name), name)
            within(getattr(self, name), name, 0.0, INERTIA_MAX_KG_M2, "kg m^2")

    def as_tuple(self) -> tuple[float, float, float, float, float, float]:
        """(Phi_1, ..., Phi_6) in Table 6 order."""
        return (self.phi1_kg_m, self.phi2_kg_m2, self.phi3_kg_m, self.phi4_kg_m2, self.phi5_kg_m, self.phi6_kg_m2)


@dataclass(frozen=True)
class Friction:
    """Non-nominal terms Phi_7..Phi_14 (Eq. 9, 10, 12; Table 6)."""

    ankle_plantar_damping_nm_s_per_rad: float
    ankle_dorsi_damping_nm_s_per_rad: float
    knee_viscous_nm_s_per_rad: float
    hip_viscous_nm_s_per_rad: float
    knee_coulomb_nm: float
    hip_coulomb_nm: float
    knee_bias_nm: float
    hip_bias_nm: float

    def __post_init__(self) -> None:
        for name in (
            "ankle_plantar_damping_nm_s_per_rad",
            "ankle_dorsi_damping_nm_s_per_rad",
            "knee_viscous_nm_s_per_rad",
            "hip_viscous_nm_s_per_rad",
            "knee_coulomb_nm",
            "hip_coulomb_nm",
        ):
            non_negative(getattr(self, name), name)
        for name in (
            "ankle_plantar_damping_nm_s_per_rad",
            "ankle_dorsi_damping_nm_s_per_rad",
            "knee_viscous_nm_s_per_rad",
            "hip_viscous_nm_s_per_rad",
        ):
            within(getattr(self, name), name, 0.0, DAMPING_MAX_NM_S_PER_RAD, "Nm s/rad")
        for name in ("knee_coulomb_nm", "hip_coulomb_nm", "knee_bias_nm", "hip_bias_nm"):
            finite(getattr(self, name), name)
            within(getattr(self, name), name, -TORQUE_MAX_NM, TORQUE_MAX_NM, "Nm")

    def as_tuple(self) -> tuple[float, ...]:
        """(Phi_7, ..., Phi_14) in Table 6 order."""
        return (
            self.ankle_plantar_damping_nm_s_per_rad,
            self.ankle_dorsi_damping_nm_s_per_rad,
            self.knee_viscous_nm_s_per_rad,
            self.hip_viscous_nm_s_per_rad,
            self.knee_coulomb_nm,
            self.hip_coulomb_nm,
            self.knee_bias_nm,
            self.hip_bias_nm,
        )


@dataclass(frozen=True)
class AnkleStiffness:
    """Prosthetic-foot moment-displacement model, Eq. 8 with theta_p (Table 3)."""

    k_p_nm_per_rad: float
    k_d_nm_per_rad: float
    theta_p_rad: float
    theta_d_rad: float
    theta_0_rad: float
    beta_rad: float

    def __post_init__(self) -> None:
        for name in ("k_p_nm_per_rad", "k_d_nm_per_rad"):
            positive(getattr(self, name), name)
            within(getattr(self, name), name, 0.0, STIFFNESS_MAX_NM_PER_RAD, "Nm/rad")
        for name in ("theta_p_rad", "theta_d_rad", "theta_0_rad"):
            finite(getattr(self, name), name)
            require(
                abs(getattr(self, name)) < 1.0, name, f"must be in radians (|value| < 1), got {getattr(self, name)!r}"
            )
        positive(self.beta_rad, "beta_rad")
        require(self.beta_rad < 1.0, "beta_rad", f"must be in radians (< 1), got {self.beta_rad!r}")

    def as_tuple(self) -> tuple[float, float, float, float, float, float]:
        """(k_p, k_d, theta_p, theta_d, theta_0, beta) in Table 3 order."""
        return (
            self.k_p_nm_per_rad,
            self.k_d_nm_per_rad,
            self.theta_p_rad,
            self.theta_d_rad,
            self.theta_0_rad,
            self.beta_rad,
        )


@dataclass(frozen=True)
class Assumptions:
    """What the paper does not give.  Each default is documented in configs/paper/model.yaml."""

    shank_mass_kg: float = 1.0
    thigh_torso_mass_kg: float = 9.47
    supported_mass_kg: float | None = None
    ankle_height_m: float = 0.05
    support_heel_m: float = -0.035
    support_toe_m: float = 0.110
    ankle_damping_threshold_rad: float = 0.0
    ankle_damping_switch_width_rad: float = 0.002
    sign_smoothing_rad_per_s: float = 0.05
    balanced_ankle_range_deg: tuple[float, float] = (-30.0, 30.0)
    gravity_m_per_s2: float = 9.81

    def __post_init__(self) -> None:
        positive(self.shank_mass_kg, "shank_mass_kg")
        positive(self.thigh_torso_mass_kg, "thigh_torso_mass_kg")
        within(self.shank_mass_kg, "shank_mass_kg", *MASS_RANGE_KG, "kg")
        within(self.thigh_torso_mass_kg, "thigh_torso_mass_kg", *MASS_RANGE_KG, "kg")
        if self.supported_mass_kg is not None:
            positive(self.supported_mass_kg, "supported_mass_kg")
            within(self.supported_mass_kg, "supported_mass_kg", *MASS_RANGE_KG, "kg")
        non_negative(self.ankle_height_m, "ankle_height_m")
        within(self.ankle_height_m, "ankle_height_m", 0.0, LENGTH_RANGE_M[1], "m")
        finite(self.support_heel_m, "support_heel_m")
        finite(self.support_toe_m, "support_toe_m")
        within(self.support_heel_m, "support_heel_m", -LENGTH_RANGE_M[1], LENGTH_RANGE_M[1], "m")
        within(self.support_toe_m, "support_toe_m", -LENGTH_RANGE_M[1], LENGTH_RANGE_M[1], "m")
        require(self.support_heel_m < self.support_toe_m, "support_toe_m", "must be ahead of support_heel_m")
        finite(self.ankle_damping_threshold_rad, "ankle_damping_threshold_rad")
        within(self.ankle_damping_threshold_rad, "ankle_damping_threshold_rad", -1.0, 1.0, "rad")
        # smoothing widths divide a velocity or an angle: below 1e-6 the tanh is a step the solvers cannot
        # integrate, above 1 rad (rad/s) it smooths away the term it models
        within(self.ankle_damping_switch_width_rad, "ankle_damping_switch_width_rad", 1e-6, 1.0, "rad")
        within(self.sign_smoothing_rad_per_s, "sign_smoothing_rad_per_s", 1e-6, 10.0, "rad/s")
        lo, hi = self.balanced_ankle_range_deg
        require(lo < hi, "balanced_ankle_range_deg", f"expected [low, high] with low < high, got {[lo, hi]}")
        within(lo, "balanced_ankle_range_deg", -90.0, 90.0, "deg")
        within(hi, "balanced_ankle_range_deg", -90.0, 90.0, "deg")
        within(self.gravity_m_per_s2, "gravity_m_per_s2", *GRAVITY_RANGE_M_PER_S2, "m/s^2")

    @property
    def supported_mass(self) -> float:
        """Mass whose weight the feet carry (ZMP denominator), kg."""
        if self.supported_mass_kg is not None:
            return self.supported_mass_kg
        return self.shank_mass_kg + self.thigh_torso_mass_kg


@dataclass(frozen=True)
class StandardErrors:
    """One-sigma standard errors carried from identification (same order as Table 6 / Table 3)."""

    phi: list[float] | None = None
    ankle: list[float] | None = None

    def __post_init__(self) -> None:
        if self.phi is not None and len(self.phi) != 14:
            raise FieldError("phi", f"expected 14 values (Phi_1..Phi_14), got {len(self.phi)}")
        if self.ankle is not None and len(self.ankle) != 6:
            raise FieldError(
                "ankle", f"expected 6 values (k_p, k_d, theta_p, theta_d, theta_0, beta), got {len(self.ankle)}"
            )
        for name in ("phi", "ankle"):
            vals = getattr(self, name)
            if vals is not None and any(not (math.isfinite(v) and v >= 0) for v in vals):
                raise FieldError(name, "standard errors must be finite and >= 0")


@dataclass(frozen=True)
class ModelParams:
    """Everything that defines a model: the body of a model YAML / HDF5 artefact."""

    links: Links
    inertial: Inertial
    friction: Friction
    ankle_stiffness: AnkleStiffness
    assumptions: Assumptions = field(default_factory=Assumptions)
    standard_errors: StandardErrors | None = None
    #: a short name for the device (shown in plot titles and the report), e.g. "child orthosis, size M"
    name: str = ""
    description: str = ""
