"""Parameter sets that identification produces and ``assemble`` consumes (Tables 3, 4, 5).

Each is written by an ``identify-*`` command as HDF5 (kind ``orthosis/*-params``,
the body as ``/params_yaml``) and can equally be typed by hand as YAML.  The
``standard_errors`` list follows the field order of the class.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from orthosis_cli import artefacts, config
from orthosis_cli.config import FieldError, finite, non_negative, positive
from orthosis_cli.model.params import AnkleStiffness, Assumptions, Links

T = TypeVar("T")


#: fields that describe a parameter set rather than being one of its estimated parameters
_NOT_PARAMETERS = ("standard_errors", "rms_nm", "description", "damping_threshold_rad")


def _check_se(obj: Any) -> None:
    se = obj.standard_errors
    if se is None:
        return
    n = len([f for f in dataclasses.fields(obj) if f.name not in _NOT_PARAMETERS])
    if len(se) != n:
        raise FieldError("standard_errors", f"expected {n} values (one per parameter), got {len(se)}")
    for v in se:
        non_negative(v, "standard_errors")


@dataclass(frozen=True)
class AnkleParams(AnkleStiffness):
    """Table 3, Eq. 8."""

    standard_errors: list[float] | None = None
    rms_nm: float | None = None
    description: str = ""

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_se(self)

    def stiffness(self) -> AnkleStiffness:
        """The Eq. 8 parameters alone, without the fit's statistics: what a model takes."""
        return AnkleStiffness(*(getattr(self, f.name) for f in dataclasses.fields(AnkleStiffness)))


@dataclass(frozen=True)
class ShankParams:
    """Table 4, Eq. 9: Phi_sn = [m1 x1, I1 + m1 x1^2] and Phi_sa = [d_ap, d_ad]."""

    mass_moment_kg_m: float
    inertia_kg_m2: float
    plantar_damping_nm_s_per_rad: float
    dorsi_damping_nm_s_per_rad: float
    standard_errors: list[float] | None = None
    rms_nm: float | None = None
    description: str = ""
    #: the switch q_r between d_ap and d_ad, relative to upright (q_r - pi/2), when known
    damping_threshold_rad: float | None = None

    def __post_init__(self) -> None:
        finite(self.mass_moment_kg_m, "mass_moment_kg_m")
        positive(self.inertia_kg_m2, "inertia_kg_m2")
        non_negative(self.plantar_damping_nm_s_per_rad, "plantar_damping_nm_s_per_rad")
        non_negative(self.dorsi_damping_nm_s_per_rad, "dorsi_damping_nm_s_per_rad")
        if self.damping_threshold_rad is not None:
            finite(self.damping_threshold_rad, "damping_threshold_rad")
        _check_se(self)


@dataclass(frozen=True)
class ThighTorsoParams:
    """Table 5, Eq. 10: Phi_ttn (four inertial terms) and Phi_tta (friction and bias)."""

    thigh_mass_moment_kg_m: float
    thigh_inertia_kg_m2: float
    trunk_mass_moment_kg_m: float
    trunk_inertia_kg_m2: float
    knee_viscous_nm_s_per_rad: float
    hip_viscous_nm_s_per_rad: float
    knee_coulomb_nm: float
    hip_coulomb_nm: float
    knee_bias_nm: float
    hip_bias_nm: float
    standard_errors: list[float] | None = None
    rms_nm: list[float] | None = None
    description: str = ""

    def __post_init__(self) -> None:
        finite(self.thigh_mass_moment_kg_m, "thigh_mass_moment_kg_m")
        positive(self.thigh_inertia_kg_m2, "thigh_inertia_kg_m2")
        finite(self.trunk_mass_moment_kg_m, "trunk_mass_moment_kg_m")
        positive(self.trunk_inertia_kg_m2, "trunk_inertia_kg_m2")
        for name in ("knee_viscous_nm_s_per_rad", "hip_viscous_nm_s_per_rad", "knee_coulomb_nm", "hip_coulomb_nm"):
            non_negative(getattr(self, name), name)
        finite(self.knee_bias_nm, "knee_bias_nm")
        finite(self.hip_bias_nm, "hip_bias_nm")
        _check_se(self)


PARAM_KINDS: dict[type, str] = {
    AnkleParams: artefacts.ANKLE_PARAMS_KIND,
    ShankParams: artefacts.SHANK_PARAMS_KIND,
    ThighTorsoParams: artefacts.THIGH_TORSO_PARAMS_KIND,
}


def read_params(cls: type[T], path: str | Path) -> T:
    """Read a parameter set from an identify artefact (HDF5) or a hand-written YAML.

    Parameters
    ----------
    cls : type
        :class:`AnkleParams`, :class:`ShankParams` or :class:`ThighTorsoParams`; it fixes the
        artefact kind expected (:data:`PARAM_KINDS`).
    path : str or Path
        The artefact; its kind is checked and its body type-checked like any config.
    """

    p = Path(path)
    data = artefacts.read_body(p, PARAM_KINDS[cls], "params_yaml")
    return config.from_mapping(cls, data, str(p))


def read_ankle_params(path: str | Path) -> AnkleParams:
    """:func:`read_params` of Table 3's parameters (kind ``orthosis/ankle-params``).

    Parameters
    ----------
    path : str or Path
        The artefact (HDF5) or hand-written YAML.
    """
    return read_params(AnkleParams, path)


def read_shank_params(path: str | Path) -> ShankParams:
    """:func:`read_params` of Table 4's parameters (kind ``orthosis/shank-params``).

    Parameters
    ----------
    path : str or Path
        The artefact (HDF5) or hand-written YAML.
    """
    return read_params(ShankParams, path)


def read_thigh_torso_params(path: str | Path) -> ThighTorsoParams:
    """:func:`read_params` of Table 5's parameters (kind ``orthosis/thigh-torso-params``).

    Parameters
    ----------
    path : str or Path
        The artefact (HDF5) or hand-written YAML.
    """
    return read_params(ThighTorsoParams, path)


@dataclass(frozen=True)
class AssembleConfig:
    """What Eq. 11 needs besides the three parameter sets, and the model's assumptions."""

    links: Links = Links(shank_length_m=0.300, thigh_length_m=0.301, trunk_length_m=0.472)
    assumptions: Assumptions = Assumptions()
    #: the assembled model's name and description (``assemble --name/--description``)
    name: str = ""
    description: str = ""


def read_params_values(path: str | Path, kind: str) -> list[float]:
    """The estimated parameters of an identify artefact, in the order of its class's fields.

    Parameters
    ----------
    path : str or Path
        An ``identify-*`` artefact (or a hand-written parameter YAML).
    kind : str
        Its kind (``orthosis/ankle-params``, ``orthosis/shank-params`` or ``orthosis/thigh-torso-params``).
    """
    cls: Any = {v: k for k, v in PARAM_KINDS.items()}[kind]
    p: Any = read_params(cls, path)
    return [float(getattr(p, f.name)) for f in dataclasses.fields(p) if f.name not in _NOT_PARAMETERS]
