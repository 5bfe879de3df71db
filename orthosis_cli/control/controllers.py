r"""The controllers of Sect. 3 and 4.1, each a vectorised map from state to torques.

Every controller offers ``torques(q, qd) -> (..., 2)`` (knee :math:`u_2`, hip
:math:`u_3`, Nm), ``signals(q, qd)`` (its internal quantities, for trajectories)
and ``jacobians()`` — :math:`P = \partial K/\partial q` and
:math:`D = \partial K/\partial\dot q` at upright rest (Eq. 20).

* :class:`MomentumController` — Eq. 15 with exact gravity compensation
  :math:`G_2 = g(c_{12}\Phi_3 + c_{123}\Phi_5)`, :math:`G_3 = g\,c_{123}\Phi_5`;
* ``linearized-mbc`` — Eq. 16, the MBC's own Jacobians as a linear law;
* :class:`LinearController` — :math:`u = -P(q - q_0) - D\dot q` (LQR form, Eq. 25);
* :class:`PassiveController` — zero torque.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli import artefacts, config
from orthosis_cli.config import FieldError, require, to_mapping
from orthosis_cli.model import Q0, Model
from orthosis_cli.model.pendulum import as_array, link_rows

Array = NDArray[Any]

CONTROLLER_KIND = artefacts.CONTROLLER_KIND
CONTROLLER_TYPES = ("mbc", "linearized-mbc", "linear", "passive")

#: the order of the eight MBC decision variables
MBC_GAIN_NAMES = ("k_h0", "k_h1", "k_h2", "k_k0", "k_k1", "k_k2", "k_h", "k_k")


@dataclass(frozen=True)
class MBCGains:
    """Gains of Eq. 15: row u_2 uses k_h0..k_h2 and k_h, row u_3 k_k0..k_k2 and k_k."""

    k_h0: float
    k_h1: float
    k_h2: float
    k_k0: float
    k_k1: float
    k_k2: float
    k_h: float
    k_k: float

    def as_array(self) -> Array:
        """The eight gains as a vector, in the order of :data:`MBC_GAIN_NAMES`."""
        return np.array([getattr(self, n) for n in MBC_GAIN_NAMES])

    @classmethod
    def from_array(cls, x: ArrayLike) -> MBCGains:
        """Gains from a vector of decision variables in the order of :data:`MBC_GAIN_NAMES`.

        Parameters
        ----------
        x : array_like
            Eight values: the momentum gains k_h0..k_h2 and k_k0..k_k2 (on L, L', L''), then the
            proportional gains k_h and k_k (Nm/rad); any shape with eight elements.
        """
        v = np.asarray(x, dtype=float).ravel()
        if v.shape != (8,):
            raise ValueError(f"expected 8 MBC gains, got {v.shape}")
        return cls(*(float(a) for a in v))


def _matrix_2x3(value: list[list[float]], key: str) -> None:
    require(
        len(value) == 2 and all(len(r) == 3 for r in value),
        key,
        f"expected a 2x3 matrix (rows knee, hip; columns ankle, knee, hip), got {[len(r) for r in value]} rows/cols",
    )


@dataclass(frozen=True)
class LinearGains:
    """u = -P (q - q0) - D qdot, P in Nm/rad and D in Nm s/rad (rows: knee, hip)."""

    P_nm_per_rad: list[list[float]]
    D_nm_s_per_rad: list[list[float]]

    def __post_init__(self) -> None:
        _matrix_2x3(self.P_nm_per_rad, "P_nm_per_rad")
        _matrix_2x3(self.D_nm_s_per_rad, "D_nm_s_per_rad")

    @property
    def P(self) -> Array:
        """Stiffness gain P as a 2x3 array, Nm/rad (rows knee, hip; columns ankle, knee, hip)."""
        return np.array(self.P_nm_per_rad, dtype=float)

    @property
    def D(self) -> Array:
        """Damping gain D as a 2x3 array, Nm s/rad (rows knee, hip; columns ankle, knee, hip)."""
        return np.array(self.D_nm_s_per_rad, dtype=float)


@dataclass(frozen=True)
class ControllerSpec:
    """Body of a controller artefact (YAML or the ``/spec_yaml`` of an HDF5 one)."""

    type: Literal["mbc", "linearized-mbc", "linear", "passive"]
    mbc: MBCGains | None = None
    linear: LinearGains | None = None
    description: str = ""

    def __post_init__(self) -> None:
        if self.type in ("mbc", "linearized-mbc") and self.mbc is None:
            raise FieldError("mbc", f"required for type {self.type!r} (gains k_h0 .. k_k)")
        if self.type == "linear" and self.linear is None:
            raise FieldError("linear", "required for type 'linear' (P_nm_per_rad, D_nm_s_per_rad)")


class Controller(Protocol):
    """What simulation, analysis and the rig need of a control law; ``name`` is its type (e.g. ``mbc``)."""

    name: str

    def torques(self, q: ArrayLike, qd: ArrayLike) -> Array:
        """Commanded knee and hip torques [u_2, u_3], Nm, shape (..., 2).

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3); they broadcast together.
        """
        ...

    def signals(self, q: ArrayLike, qd: ArrayLike) -> dict[str, Array]:
        """The law's internal quantities by name, each shape (...), recorded in trajectories; may be empty.

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3).
        """
        ...

    def jacobians(self) -> tuple[Array, Array]:
        r"""Eq. 20 at upright rest: :math:`P = \partial K/\partial q`, :math:`D = \partial K/\partial\dot q`, 2x3 each.

        P in Nm/rad, D in Nm s/rad; rows knee, hip; columns ankle, knee, hip.
        """
        ...


def mbc_basis(model: Model) -> tuple[Array, Array, Array, Array]:
    r"""Eq. 16 as an affine map of the gains: :math:`P = P_0 + \sum_i k_i P_i`, same for D.

    Returns ``(P0, Pk, D0, Dk)`` with ``Pk``, ``Dk`` of shape (8, 2, 3) in the
    order of :data:`MBC_GAIN_NAMES`.  All numbers come from the model at upright:

    * :math:`\partial L'/\partial q = g[\Phi_1+\Phi_3+\Phi_5, \Phi_3+\Phi_5, \Phi_5]`;
    * :math:`\partial L/\partial\dot q = ` cumulative sums of Appendix 1's first row;
    * :math:`\partial L''/\partial\dot q = g[\Phi_1+\Phi_3+\Phi_5, \Phi_3+\Phi_5, \Phi_5]`;
    * gravity compensation: :math:`\partial G_2/\partial q = -g[\Phi_3+\Phi_5, \Phi_3+\Phi_5, \Phi_5]`,
      :math:`\partial G_3/\partial q = -g\Phi_5[1, 1, 1]`.

    Parameters
    ----------
    model : Model
        The identified model: Phi_1..Phi_6 and g.
    """
    p1, _, p3, _, p5, _ = model.geometry.phi
    g = model.g
    dLp_dq = g * np.array([p1 + p3 + p5, p3 + p5, p5])
    rows = link_rows(model.geometry, Q0)
    dL_dqd = np.cumsum(rows[::-1])[::-1]  # omega = T qd, so dL/dqd_j = sum_{k>=j} r_k
    dLpp_dqd = dLp_dq.copy()
    P0 = model.gravity_jacobian_upright()[1:, :]  # the controller adds +G_2, +G_3
    D0 = np.zeros((2, 3))
    Pk = np.zeros((8, 2, 3))
    Dk = np.zeros((8, 2, 3))
    for row, (i0, i1, i2, ip, jp) in enumerate(((0, 1, 2, 6, 0), (3, 4, 5, 7, 1))):
        Dk[i0, row] = dL_dqd
        Pk[i1, row] = dLp_dq
        Dk[i2, row] = dLpp_dqd
        Pk[ip, row, jp] = 1.0
    return P0, Pk, D0, Dk


class MomentumController:
    """Eq. 15: a linear combination of L, L', L'' plus proportional terms and gravity compensation."""

    name = "mbc"

    def __init__(self, model: Model, gains: MBCGains) -> None:
        self.model = model
        self.gains = gains
        k = gains.as_array()
        self._K = np.array([[k[0], k[1], k[2]], [k[3], k[4], k[5]]])

    def signals(self, q: ArrayLike, qd: ArrayLike) -> dict[str, Array]:
        """L, L' and L'' (Eq. 13-14) as ``L``, ``L_prime``, ``L_double_prime``; kg m^2/s, Nm, Nm/s.

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3).
        """
        L, Lp, Lpp = self.model.momentum(q, qd)
        return {"L": L, "L_prime": Lp, "L_double_prime": Lpp}

    def torques(self, q: ArrayLike, qd: ArrayLike) -> Array:
        r"""Eq. 15, [u_2, u_3] in Nm, shape (..., 2).

        Each row is its momentum gains times :math:`[L, L', L'']`, a proportional term
        (:math:`k_h(q_1 - \pi/2)` on the knee, :math:`k_k q_2` on the hip) and the exact gravity
        compensation :math:`G_2` or :math:`G_3`.

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3).
        """
        qa = as_array(q)
        L, Lp, Lpp = self.model.momentum(qa, qd)
        lv = np.stack([L, Lp, Lpp], axis=-1)
        u = lv @ self._K.T
        G = self.model.gravity(qa)
        u2 = u[..., 0] + self.gains.k_h * (qa[..., 0] - math.pi / 2) + G[..., 1]
        u3 = u[..., 1] + self.gains.k_k * qa[..., 1] + G[..., 2]
        return np.stack([u2, u3], axis=-1)

    def jacobians(self) -> tuple[Array, Array]:
        """Eq. 16: P (Nm/rad) and D (Nm s/rad), 2x3 each, from :func:`mbc_basis` and these gains."""
        P0, Pk, D0, Dk = mbc_basis(self.model)
        k = self.gains.as_array()
        return P0 + np.tensordot(k, Pk, 1), D0 + np.tensordot(k, Dk, 1)


class LinearController:
    """u = -P (q - q0) - D qdot."""

    def __init__(self, P: ArrayLike, D: ArrayLike, name: str = "linear") -> None:
        self.P = np.asarray(P, dtype=float).reshape(2, 3)
        self.D = np.asarray(D, dtype=float).reshape(2, 3)
        self.name = name

    def signals(self, q: ArrayLike, qd: ArrayLike) -> dict[str, Array]:
        """No internal quantities: an empty mapping.

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s); not used.
        """
        return {}

    def torques(self, q: ArrayLike, qd: ArrayLike) -> Array:
        r"""Eq. 25, :math:`u = -P(q - q_0) - D\dot q`: [u_2, u_3] in Nm, shape (..., 2).

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3).
        """
        dq = as_array(q) - Q0
        return -(dq @ self.P.T) - as_array(qd) @ self.D.T

    def jacobians(self) -> tuple[Array, Array]:
        """Eq. 20's Jacobians ``(-P, -D)``: the law's gains with the sign of the feedback."""
        return -self.P, -self.D


class PassiveController:
    """No actuator torque: the orthosis as a passive frame."""

    name = "passive"

    def signals(self, q: ArrayLike, qd: ArrayLike) -> dict[str, Array]:
        """No internal quantities: an empty mapping.

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s); not used.
        """
        return {}

    def torques(self, q: ArrayLike, qd: ArrayLike) -> Array:
        """Zero knee and hip torques, shape (..., 2) for the broadcast batch shape of q and qd.

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3); only their shapes are used.
        """
        shape = np.broadcast_shapes(np.shape(q), np.shape(qd))[:-1]
        return np.zeros((*shape, 2))

    def jacobians(self) -> tuple[Array, Array]:
        """Zero P and D (2x3 each): the passive frame feeds nothing back."""
        return np.zeros((2, 3)), np.zeros((2, 3))


def make_controller(spec: ControllerSpec, model: Model) -> Controller:
    """Instantiate the controller a spec describes, for a given model.

    ``linearized-mbc`` becomes a :class:`LinearController` with the MBC's Eq. 16 Jacobians as its gains.

    Parameters
    ----------
    spec : ControllerSpec
        The controller's type and gains.
    model : Model
        The identified model; the MBC takes its momentum and gravity terms, and the linearised MBC its
        Jacobians at upright, from it (the linear and passive laws ignore it).
    """
    if spec.type == "mbc":
        assert spec.mbc is not None
        return MomentumController(model, spec.mbc)
    if spec.type == "linearized-mbc":
        assert spec.mbc is not None
        P, D = MomentumController(model, spec.mbc).jacobians()
        return LinearController(-P, -D, name="linearized-mbc")
    if spec.type == "linear":
        assert spec.linear is not None
        return LinearController(spec.linear.P, spec.linear.D)
    return PassiveController()


def read_spec(path: str | Path, overrides: tuple[str, ...] | list[str] = ()) -> ControllerSpec:
    """A controller spec from a gains YAML, or from an HDF5 artefact (controller or synthesis).

    Design artefacts are accepted too; each holds its controller's spec in ``/spec_yaml``.

    Parameters
    ----------
    path : str or Path
        A controller YAML, or an HDF5 controller, synthesis or design artefact.
    overrides : sequence of str
        ``dotted.key=value`` changes (``--set``) applied to the body before it is validated.
    """
    p = Path(path)
    kinds = (artefacts.CONTROLLER_KIND, artefacts.SYNTHESIS_KIND, artefacts.DESIGN_KIND)
    data = artefacts.read_body(p, kinds, "spec_yaml")
    data = config.apply_overrides(data, overrides, str(p))
    return config.from_mapping(ControllerSpec, data, str(p))


def spec_to_mapping(spec: ControllerSpec) -> dict[str, Any]:
    """The spec as a plain mapping for a YAML body: ``type`` plus those of ``mbc``, ``linear``, ``description`` set.

    Parameters
    ----------
    spec : ControllerSpec
        The controller's type and gains.
    """
    out: dict[str, Any] = {"type": spec.type}
    if spec.mbc is not None:
        out["mbc"] = to_mapping(spec.mbc)
    if spec.linear is not None:
        out["linear"] = to_mapping(spec.linear)
    if spec.description:
        out["description"] = spec.description
    return out


def load_controller(path: str | Path, model: Model) -> Controller:
    """The controller an artefact describes (see :func:`read_spec`), instantiated for a model.

    Parameters
    ----------
    path : str or Path
        A controller YAML, or an HDF5 controller, synthesis or design artefact.
    model : Model
        The identified model the controller acts on.
    """
    return make_controller(read_spec(path), model)
