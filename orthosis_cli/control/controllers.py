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
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli import artefacts, config
from orthosis_cli.config import FieldError, require, to_mapping
from orthosis_cli.control import kinds
from orthosis_cli.model import Q0, Model, actuators
from orthosis_cli.model.pendulum import as_array, link_rows

Array = NDArray[Any]

CONTROLLER_KIND = artefacts.CONTROLLER_KIND
#: the built-in kinds (every registered kind: :func:`orthosis_cli.control.kinds.names`)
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

    def __post_init__(self) -> None:
        for name in MBC_GAIN_NAMES:
            _finite(getattr(self, name), name)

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


def _finite(value: float, key: str) -> None:
    require(math.isfinite(value), key, f"must be a finite number, got {value!r}")


def _matrix(value: list[list[float]], key: str, cols: int = 3, what: str = "columns ankle, knee, hip") -> None:
    require(
        len(value) == 2 and all(len(r) == cols for r in value),
        key,
        f"expected a 2x{cols} matrix (rows knee, hip; {what}), got {[len(r) for r in value]} rows/cols",
    )
    for i, row in enumerate(value):
        for j, v in enumerate(row):
            _finite(v, f"{key}[{i}][{j}]")


def _matrix_2x3(value: list[list[float]], key: str) -> None:
    _matrix(value, key)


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
class IntegralAction:
    r"""Integral action on the law's proportional errors, with clamping anti-windup.

    For type ``mbc`` the integrals are those of its two proportional terms (Eq. 15):
    :math:`u_2 \mathrel{+}= k_{ih}\int(q_1 - \pi/2)\,dt` and :math:`u_3 \mathrel{+}= k_{ik}\int q_2\,dt`.
    For type ``linear`` they are those of the actuated joints' errors,
    :math:`u \mathrel{-}= K_I \int [q_2, q_3]^\top dt` (``KI_nm_per_rad_s``, rows knee and hip), in the
    sign convention of P and D.  The ankle's error is not integrated there: with two actuators, two
    integrators are all that can be driven to zero.

    Anti-windup is **clamping** (conditional integration): the integrators hold while either command
    is at or beyond ``torque_limit_nm``, and each integral is kept within ``state_limit_rad_s``.
    """

    k_ih: float | None = None
    k_ik: float | None = None
    KI_nm_per_rad_s: list[list[float]] | None = None
    state_limit_rad_s: float = 0.5
    torque_limit_nm: float = actuators.PEAK_TORQUE_NM

    def __post_init__(self) -> None:
        for name in ("k_ih", "k_ik"):
            v = getattr(self, name)
            if v is not None:
                _finite(v, name)
        if self.KI_nm_per_rad_s is not None:
            _matrix(self.KI_nm_per_rad_s, "KI_nm_per_rad_s", 2, "columns the integrals of q_2, q_3")
        require(
            math.isfinite(self.state_limit_rad_s) and self.state_limit_rad_s > 0,
            "state_limit_rad_s",
            f"must be a positive number (rad s), got {self.state_limit_rad_s!r}",
        )
        require(
            self.torque_limit_nm > 0,
            "torque_limit_nm",
            f"must be positive (Nm; .inf for no anti-windup), got {self.torque_limit_nm!r}",
        )


@dataclass(frozen=True)
class ThirdCondition:
    r"""The third condition (Sect. 6): a term in the link velocity that L and L'' cannot see.

    :math:`L = r(q)\cdot\omega` and :math:`L'' = s(q)\cdot\omega` (Eq. 13-14) vanish together on the
    line of link velocities :math:`\omega` along :math:`r \times s`, so the MBC can drive L and L'' to
    zero while the pendulum still moves.  :math:`\nu = (r\times s)\cdot\omega / (|r|\,|s|)` measures
    that motion; with :math:`u_2 \mathrel{+}= k_{\nu,knee}\,\nu`, :math:`u_3 \mathrel{+}= k_{\nu,hip}\,\nu`
    the law acts on it, and :math:`L = L'' = \nu = 0` holds only at rest.  Gains in Nm s/rad.
    """

    k_nu_knee: float = 0.0
    k_nu_hip: float = 0.0

    def __post_init__(self) -> None:
        _finite(self.k_nu_knee, "k_nu_knee")
        _finite(self.k_nu_hip, "k_nu_hip")


@dataclass(frozen=True)
class ControllerSpec:
    """Body of a controller artefact (YAML or the ``/spec_yaml`` of an HDF5 one).

    ``integral`` (types ``mbc`` and ``linear``), ``third_condition`` and ``foot_in_momentum`` (type
    ``mbc``: the foot's torque in L' and L'', Sect. 6's fifth limitation) are the variants beyond the
    paper; without them a spec is the paper's law.
    """

    type: str
    mbc: MBCGains | None = None
    linear: LinearGains | None = None
    integral: IntegralAction | None = None
    third_condition: ThirdCondition | None = None
    foot_in_momentum: bool = False
    description: str = ""
    #: the parameters of a registered kind beyond the built-in ones (its own section, read by :func:`read_spec`)
    params: Any = None

    def __post_init__(self) -> None:
        if self.type not in kinds.KINDS:
            raise FieldError("type", f"expected one of {', '.join(repr(k) for k in kinds.KINDS)}, got {self.type!r}")
        kind = kinds.get(self.type)
        if kind.params is not None and not isinstance(self.params, kind.params):
            raise FieldError(kind.section or "type", f"required for type {self.type!r}")
        if self.type in ("mbc", "linearized-mbc") and self.mbc is None:
            raise FieldError("mbc", f"required for type {self.type!r} (gains k_h0 .. k_k)")
        if self.type == "linear" and self.linear is None:
            raise FieldError("linear", "required for type 'linear' (P_nm_per_rad, D_nm_s_per_rad)")
        i = self.integral
        if i is not None:
            if self.type not in ("mbc", "linear"):
                raise FieldError("integral", f"type {self.type!r} has no proportional term to integrate (mbc, linear)")
            if self.type == "mbc":
                if i.KI_nm_per_rad_s is not None:
                    raise FieldError("integral.KI_nm_per_rad_s", "belongs to type linear; type mbc takes k_ih and k_ik")
                if i.k_ih is None or i.k_ik is None:
                    raise FieldError("integral", "type mbc needs k_ih and k_ik (Nm/(rad s))")
            else:
                if i.k_ih is not None or i.k_ik is not None:
                    raise FieldError("integral.k_ih", "belongs to type mbc; type linear takes KI_nm_per_rad_s (2x2)")
                if i.KI_nm_per_rad_s is None:
                    raise FieldError("integral", "type linear needs KI_nm_per_rad_s (2x2, Nm/(rad s))")
        if self.third_condition is not None and self.type != "mbc":
            raise FieldError("third_condition", f"only type mbc has the third condition, not {self.type!r}")
        if self.foot_in_momentum and self.type != "mbc":
            raise FieldError("foot_in_momentum", f"only type mbc has momentum terms, not {self.type!r}")


class Controller(Protocol):
    """What simulation, analysis and the rig need of a control law; ``name`` is its type (e.g. ``mbc``)."""

    name: str
    #: integrator states the law carries: 0 (a static law) or 3 (the integrals of q_1 - pi/2, q_2, q_3)
    n_states: int

    def torques(self, q: ArrayLike, qd: ArrayLike, z: ArrayLike | None = None, t: ArrayLike | None = None) -> Array:
        """Commanded knee and hip torques [u_2, u_3], Nm, shape (..., 2).

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3); they broadcast together.
        z : array_like, optional
            The integrator states (rad s), shape (..., 3); zero when omitted.
        t : float, optional
            The time since the law started, s (scalar or broadcast with the batch), for a time-varying
            law; a static one ignores it.
        """
        ...

    def state_rate(self, q: ArrayLike, qd: ArrayLike, z: ArrayLike, u: ArrayLike) -> Array:
        """dz/dt of the integrator states (..., 3), held by the anti-windup (zeros for a static law).

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s) the law sees, shape (..., 3).
        z : array_like
            The integrator states (rad s), shape (..., 3).
        u : array_like
            The commands :meth:`torques` gave for them (Nm), shape (..., 2).
        """
        ...

    def clamp_states(self, z: ArrayLike) -> Array:
        """The integrator states within their limit (after each step of an integrator).

        Parameters
        ----------
        z : array_like
            The integrator states (rad s), shape (..., 3).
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

    def pack(self, c: Array, layout: Mapping[str, int]) -> None:
        """Write the law into the compiled engine's controller vector (its code and coefficients).

        Parameters
        ----------
        c : ndarray
            The vector (:func:`orthosis_cli.sim.kernel.pack_controller` made it, zeros and no limits).
        layout : mapping
            The engine's offsets and codes (:data:`orthosis_cli.sim.kernel.LAYOUT`).
        """
        ...


def null_space_row(model: Model) -> Array:
    r""":math:`\partial\nu/\partial\dot q` at upright rest (:class:`ThirdCondition`), shape (3,).

    :math:`\nu` is linear in :math:`\omega = T\dot q`, and vanishes at rest, so only its velocity
    Jacobian is non-zero: :math:`(r\times s)^\top T/(|r|\,|s|)` with r, s at upright.

    Parameters
    ----------
    model : Model
        The controller's model.
    """
    p1, _, p3, _, p5, _ = model.geometry.phi
    r = link_rows(model.geometry, Q0)
    sv = model.g * np.array([p1, p3, p5])  # s at upright: every absolute link angle is pi/2
    n = np.cross(r, sv) / (np.linalg.norm(r) * np.linalg.norm(sv))
    return np.asarray(np.cumsum(n[::-1])[::-1])  # omega = T qd, so d/dqd_j = sum_{k>=j} n_k


def mbc_basis(model: Model, foot_in_momentum: bool = False) -> tuple[Array, Array, Array, Array]:
    r"""Eq. 16 as an affine map of the gains: :math:`P = P_0 + \sum_i k_i P_i`, same for D.

    Returns ``(P0, Pk, D0, Dk)`` with ``Pk``, ``Dk`` of shape (8, 2, 3) in the
    order of :data:`MBC_GAIN_NAMES`.  All numbers come from the model at upright:

    * :math:`\partial L'/\partial q = g[\Phi_1+\Phi_3+\Phi_5, \Phi_3+\Phi_5, \Phi_5]`;
    * :math:`\partial L/\partial\dot q = ` cumulative sums of Appendix 1's first row;
    * :math:`\partial L''/\partial\dot q = g[\Phi_1+\Phi_3+\Phi_5, \Phi_3+\Phi_5, \Phi_5]`;
    * gravity compensation: :math:`\partial G_2/\partial q = -g[\Phi_3+\Phi_5, \Phi_3+\Phi_5, \Phi_5]`,
      :math:`\partial G_3/\partial q = -g\Phi_5[1, 1, 1]`.

    With ``foot_in_momentum``, L' gains the foot's torque :math:`u_1(q_1)` and L'' its rate
    :math:`u_1'(q_1)\,\dot q_1`: both add the foot's slope at upright to the ankle column.

    Parameters
    ----------
    model : Model
        The identified model: Phi_1..Phi_6 and g.
    foot_in_momentum : bool
        Whether the law's momentum terms include the foot's torque.
    """
    p1, _, p3, _, p5, _ = model.geometry.phi
    g = model.g
    dLp_dq = g * np.array([p1 + p3 + p5, p3 + p5, p5])
    rows = link_rows(model.geometry, Q0)
    dL_dqd = np.cumsum(rows[::-1])[::-1]  # omega = T qd, so dL/dqd_j = sum_{k>=j} r_k
    dLpp_dqd = dLp_dq.copy()
    if foot_in_momentum:
        slope = float(model.ankle.torque_slope(Q0[0]))
        dLp_dq = dLp_dq + np.array([slope, 0.0, 0.0])
        dLpp_dqd = dLpp_dqd + np.array([slope, 0.0, 0.0])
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


class StaticLaw:
    """A law without integrator states: what :class:`Controller` asks of one that has none."""

    n_states = 0

    def state_rate(self, q: ArrayLike, qd: ArrayLike, z: ArrayLike, u: ArrayLike) -> Array:
        """Zeros: nothing integrates.

        Parameters
        ----------
        q, qd : array_like
            Joint angles and velocities, shape (..., 3).
        z : array_like
            Integrator states, shape (..., 3).
        u : array_like
            Commands, shape (..., 2).
        """
        shape = np.broadcast_shapes(np.shape(q), np.shape(qd))
        return np.zeros(shape)

    def clamp_states(self, z: ArrayLike) -> Array:
        """``z`` unchanged.

        Parameters
        ----------
        z : array_like
            Integrator states, shape (..., 3).
        """
        return np.asarray(z, dtype=float)


class IntegralLaw(StaticLaw):
    r"""Integral action :math:`u \mathrel{+}= K_I z` on a law, with clamping anti-windup.

    ``KI`` (2x3, Nm/(rad s)) maps the integrals :math:`z = \int [q_1 - \pi/2, q_2, q_3]\,dt` onto
    [u_2, u_3]; the integrators hold while either command is at ``torque_limit`` and stay within
    ``state_limit``.  This is the arithmetic of the compiled engine, which pins to it.

    Parameters
    ----------
    KI : array_like
        Integral gains in the engine's form, 2x3 (rows knee, hip).
    state_limit : float
        :math:`|z_j|` at most this, rad s.
    torque_limit : float
        The commands' magnitude at which the integrators hold, Nm.
    """

    #: the joints whose errors the law integrates (the columns of KI it uses), for the linearisation
    integrated: tuple[int, ...] = (0, 1, 2)

    def __init__(self, KI: ArrayLike, state_limit: float, torque_limit: float) -> None:
        self.KI = np.asarray(KI, dtype=float).reshape(2, 3)
        self.state_limit = float(state_limit)
        self.torque_limit = float(torque_limit)
        self.n_states = 3

    def integral_torque(self, z: ArrayLike | None) -> Array | float:
        """:math:`K_I z`, Nm, shape (..., 2) (0 without states).

        Parameters
        ----------
        z : array_like, optional
            The integrator states, shape (..., 3).
        """
        if z is None:
            return 0.0
        return np.asarray(z, dtype=float) @ self.KI.T

    def state_rate(self, q: ArrayLike, qd: ArrayLike, z: ArrayLike, u: ArrayLike) -> Array:
        """The errors being integrated; zero while a command is at the torque limit, or outwards at the state limit.

        Parameters
        ----------
        q, qd : array_like
            Joint angles and velocities the law sees, shape (..., 3).
        z : array_like
            Integrator states, shape (..., 3).
        u : array_like
            The commands for them, shape (..., 2).
        """
        e = as_array(q) - Q0
        za = np.asarray(z, dtype=float)
        hold = np.any(np.abs(np.asarray(u, dtype=float)) >= self.torque_limit, axis=-1)
        rate = np.where(hold[..., None], 0.0, e)
        # an integral at its limit does not grow outwards
        return np.where((np.abs(za) >= self.state_limit) & (rate * za > 0.0), 0.0, rate)

    def clamp_states(self, z: ArrayLike) -> Array:
        r"""Each integral within :math:`\pm` ``state_limit``.

        Parameters
        ----------
        z : array_like
            Integrator states, shape (..., 3).
        """
        return np.clip(np.asarray(z, dtype=float), -self.state_limit, self.state_limit)

    def pack_integral(self, c: Array, layout: Mapping[str, int]) -> None:
        """Write the integral gains and the anti-windup limits (nothing without integrator states).

        Parameters
        ----------
        c : ndarray
            The engine's controller vector.
        layout : mapping
            Its offsets and codes (:data:`orthosis_cli.sim.kernel.LAYOUT`).
        """
        if self.n_states:
            c[layout["C_KI"] : layout["C_KI"] + 6] = self.KI.ravel()
            c[layout["C_ILIM"]] = self.state_limit
            c[layout["C_ULIM"]] = self.torque_limit


class MomentumController(IntegralLaw):
    r"""Eq. 15: a linear combination of L, L', L'' plus proportional terms and gravity compensation.

    With ``integral`` it integrates its proportional errors; with ``k_nu`` it adds the third condition
    (:class:`ThirdCondition`); with ``foot_in_momentum`` its L' and L'' include the foot's torque
    :math:`u_1(q_1)` and its rate :math:`u_1'(q_1)\,\dot q_1`.

    Parameters
    ----------
    model : Model
        The controller's model (its momentum terms, gravity compensation and foot).
    gains : MBCGains
        The eight gains of Eq. 15.
    integral : IntegralAction, optional
        Integral gains k_ih, k_ik and the anti-windup limits.
    third_condition : ThirdCondition, optional
        The gains on the null-space velocity nu.
    foot_in_momentum : bool
        Include the foot's torque in L' and L''.
    """

    name = "mbc"
    integrated = (0, 1)

    def __init__(
        self,
        model: Model,
        gains: MBCGains,
        integral: IntegralAction | None = None,
        third_condition: ThirdCondition | None = None,
        foot_in_momentum: bool = False,
    ) -> None:
        KI = np.zeros((2, 3))
        if integral is not None:
            KI[0, 0] = float(integral.k_ih or 0.0)
            KI[1, 1] = float(integral.k_ik or 0.0)
            super().__init__(KI, integral.state_limit_rad_s, integral.torque_limit_nm)
        else:
            super().__init__(KI, math.inf, math.inf)
            self.n_states = 0
        self.model = model
        self.gains = gains
        self.integral = integral
        self.third_condition = third_condition
        self.k_nu = np.array([third_condition.k_nu_knee, third_condition.k_nu_hip]) if third_condition else np.zeros(2)
        self.foot_in_momentum = foot_in_momentum
        k = gains.as_array()
        self._K = np.array([[k[0], k[1], k[2]], [k[3], k[4], k[5]]])

    def momentum_terms(self, q: ArrayLike, qd: ArrayLike) -> tuple[Array, Array, Array]:
        """L, L', L'' as the law sees them (with the foot's torque when ``foot_in_momentum``).

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3).
        """
        L, Lp, Lpp = self.model.momentum(q, qd)
        if self.foot_in_momentum:
            q1 = as_array(q)[..., 0]
            Lp = Lp + self.model.ankle.torque(q1)
            Lpp = Lpp + self.model.ankle.torque_slope(q1) * as_array(qd)[..., 0]
        return L, Lp, Lpp

    def null_space_velocity(self, q: ArrayLike, qd: ArrayLike) -> Array:
        r""":math:`\nu = (r\times s)\cdot\omega/(|r|\,|s|)`, rad/s (:class:`ThirdCondition`).

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3).
        """
        qa = as_array(q)
        p1, _, p3, _, p5, _ = self.model.geometry.phi
        g = self.model.g
        r = link_rows(self.model.geometry, qa)
        s1 = np.sin(qa[..., 0])
        s12 = np.sin(qa[..., 0] + qa[..., 1])
        s123 = np.sin(qa[..., 0] + qa[..., 1] + qa[..., 2])
        sv = np.stack([g * p1 * s1, g * p3 * s12, g * p5 * s123], axis=-1)
        w = np.cumsum(as_array(qd), axis=-1)
        n = np.cross(r, sv)
        rn = np.sqrt(np.sum(r * r, axis=-1))
        sn = np.sqrt(np.sum(sv * sv, axis=-1))
        num = np.sum(n * w, axis=-1)
        return np.asarray(np.where(sn > 0.0, num / (rn * np.where(sn > 0.0, sn, 1.0)), 0.0))

    def signals(self, q: ArrayLike, qd: ArrayLike) -> dict[str, Array]:
        """L, L' and L'' (Eq. 13-14) along the trajectory, and nu with the third condition.

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3).
        """
        L, Lp, Lpp = self.momentum_terms(q, qd)
        out = {"L": L, "L_prime": Lp, "L_double_prime": Lpp}
        if self.third_condition is not None:
            out["nu"] = self.null_space_velocity(q, qd)
        return out

    def torques(self, q: ArrayLike, qd: ArrayLike, z: ArrayLike | None = None, t: ArrayLike | None = None) -> Array:
        """Eq. 15 with exact gravity compensation, plus the variants' terms; Nm, shape (..., 2).

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3).
        z : array_like, optional
            The integrator states (rad s), shape (..., 3).
        t : float, optional
            The time since the law started, s (scalar or broadcast with the batch), for a time-varying
            law; a static one ignores it.
        """
        qa = as_array(q)
        L, Lp, Lpp = self.momentum_terms(qa, qd)
        lv = np.stack([L, Lp, Lpp], axis=-1)
        u = lv @ self._K.T
        G = self.model.gravity(qa)
        u2 = u[..., 0] + self.gains.k_h * (qa[..., 0] - math.pi / 2) + G[..., 1]
        u3 = u[..., 1] + self.gains.k_k * qa[..., 1] + G[..., 2]
        if self.third_condition is not None:
            nu = self.null_space_velocity(qa, qd)
            u2 = u2 + self.k_nu[0] * nu
            u3 = u3 + self.k_nu[1] * nu
        return np.stack([u2, u3], axis=-1) + self.integral_torque(z)

    def jacobians(self) -> tuple[Array, Array]:
        """Eq. 16 (with the variants' terms): P and D at upright rest, 2x3 each."""
        P0, Pk, D0, Dk = mbc_basis(self.model, self.foot_in_momentum)
        k = self.gains.as_array()
        P = P0 + np.tensordot(k, Pk, 1)
        D = D0 + np.tensordot(k, Dk, 1) + np.outer(self.k_nu, null_space_row(self.model))
        return P, D

    def pack(self, c: Array, layout: Mapping[str, int]) -> None:
        """The engine's MBC law: the gains, the controller's own model, the third condition and the foot.

        Parameters
        ----------
        c : ndarray
            The engine's controller vector.
        layout : mapping
            Its offsets and codes (:data:`orthosis_cli.sim.kernel.LAYOUT`).
        """
        L, m = layout, self.model
        c[L["C_CODE"]] = L["CTRL_MBC"]
        c[L["C_GAINS"] : L["C_GAINS"] + 8] = self.gains.as_array()
        c[L["C_PHI"] : L["C_PHI"] + 6] = m.geometry.phi
        c[L["C_L1"]], c[L["C_L2"]], c[L["C_G"]] = m.geometry.l1, m.geometry.l2, m.geometry.g
        c[L["C_ANKLE"] : L["C_ANKLE"] + 7] = (*m.params.ankle_stiffness.as_tuple(), m.ankle.theta_star)
        c[L["C_KNU"] : L["C_KNU"] + 2] = self.k_nu
        c[L["C_FOOT_IN_MOMENTUM"]] = float(self.foot_in_momentum)
        self.pack_integral(c, L)


class LinearController(IntegralLaw):
    """u = -P (q - q0) - D qdot (- K_I times the integrals of q_2, q_3 with integral action).

    Parameters
    ----------
    P, D : array_like
        Stiffness (Nm/rad) and damping (Nm s/rad) gains, 2x3 each.
    name : str
        The law's name in trajectories.
    KI : array_like, optional
        Integral gains on [int q_2, int q_3], 2x2, Nm/(rad s), in the sign convention of P.
    state_limit, torque_limit : float
        The anti-windup limits (rad s, Nm).
    """

    integrated = (1, 2)

    def __init__(
        self,
        P: ArrayLike,
        D: ArrayLike,
        name: str = "linear",
        KI: ArrayLike | None = None,
        state_limit: float = math.inf,
        torque_limit: float = math.inf,
    ) -> None:
        K = np.zeros((2, 3))
        if KI is not None:
            K[:, 1:] = -np.asarray(KI, dtype=float).reshape(2, 2)
        super().__init__(K, state_limit, torque_limit)
        if KI is None:
            self.n_states = 0
        self.P = np.asarray(P, dtype=float).reshape(2, 3)
        self.D = np.asarray(D, dtype=float).reshape(2, 3)
        self.name = name

    def signals(self, q: ArrayLike, qd: ArrayLike) -> dict[str, Array]:
        """None: a linear law has no internal quantities worth recording.

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3); unused.
        """
        return {}

    def torques(self, q: ArrayLike, qd: ArrayLike, z: ArrayLike | None = None, t: ArrayLike | None = None) -> Array:
        r""":math:`u = -P(q - q_0) - D\dot q` (:math:`- K_I z` with integral action), Nm, shape (..., 2).

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3).
        z : array_like, optional
            The integrator states (rad s), shape (..., 3).
        t : float, optional
            The time since the law started, s (scalar or broadcast with the batch), for a time-varying
            law; a static one ignores it.
        """
        dq = as_array(q) - Q0
        return -(dq @ self.P.T) - as_array(qd) @ self.D.T + self.integral_torque(z)

    def jacobians(self) -> tuple[Array, Array]:
        """The law's own gains: -P and -D (the Jacobians of u at upright rest)."""
        return -self.P, -self.D

    def pack(self, c: Array, layout: Mapping[str, int]) -> None:
        """The engine's linear law: P and D, row by row, and the integral action.

        Parameters
        ----------
        c : ndarray
            The engine's controller vector.
        layout : mapping
            Its offsets and codes (:data:`orthosis_cli.sim.kernel.LAYOUT`).
        """
        g0 = layout["C_GAINS"]
        c[layout["C_CODE"]] = layout["CTRL_LINEAR"]
        c[g0 : g0 + 6] = self.P.ravel()
        c[g0 + 6 : g0 + 12] = self.D.ravel()
        self.pack_integral(c, layout)


class PassiveController(StaticLaw):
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

    def torques(self, q: ArrayLike, qd: ArrayLike, z: ArrayLike | None = None, t: ArrayLike | None = None) -> Array:
        """Zero knee and hip torques, shape (..., 2) for the broadcast batch shape of q and qd.

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3); only their shapes are used.
        z : array_like, optional
            Integrator states; not used.
        t : float, optional
            The time since the law started, s (scalar or broadcast with the batch), for a time-varying
            law; a static one ignores it.
        """
        shape = np.broadcast_shapes(np.shape(q), np.shape(qd))[:-1]
        return np.zeros((*shape, 2))

    def jacobians(self) -> tuple[Array, Array]:
        """Zero P and D (2x3 each): the passive frame feeds nothing back."""
        return np.zeros((2, 3)), np.zeros((2, 3))

    def pack(self, c: Array, layout: Mapping[str, int]) -> None:
        """The engine's passive law (its code alone).

        Parameters
        ----------
        c : ndarray
            The engine's controller vector.
        layout : mapping
            Its offsets and codes (:data:`orthosis_cli.sim.kernel.LAYOUT`).
        """
        c[layout["C_CODE"]] = layout["CTRL_PASSIVE"]


class SampledLaw:
    """A law run at a host's rate: its integrator states advanced by forward Euler between periods.

    This is how a rig host runs a law with integral action; a static law passes through unchanged.

    Parameters
    ----------
    controller : Controller
        The law.
    shape : tuple of int
        The batch of legs it runs on (the rig: (2,)).
    """

    def __init__(self, controller: Controller, shape: tuple[int, ...]) -> None:
        self.controller = controller
        self.z = np.zeros((*shape, 3)) if controller.n_states else None

    def torques(self, q: ArrayLike, qd: ArrayLike, t: float | None = None) -> Array:
        """The commands for this period's estimates, from the integrators' current states.

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (*shape, 3).
        t : float, optional
            The time since the law started, s (a time-varying law's clock).
        """
        return self.controller.torques(q, qd, self.z, t)

    def advance(self, q: ArrayLike, qd: ArrayLike, u: ArrayLike, dt: float) -> None:
        """Integrate over the ``dt`` until the next period (the anti-windup sees the commands ``u``).

        Parameters
        ----------
        q, qd : array_like
            This period's estimates, shape (*shape, 3).
        u : array_like
            The commands :meth:`torques` gave, shape (*shape, 2).
        dt : float
            Time to the next period, s.
        """
        if self.z is not None:
            rate = self.controller.state_rate(q, qd, self.z, u)
            self.z = self.controller.clamp_states(self.z + dt * rate)


def _make_mbc(spec: ControllerSpec, model: Model) -> Controller:
    assert spec.mbc is not None
    return MomentumController(model, spec.mbc, spec.integral, spec.third_condition, spec.foot_in_momentum)


def _make_linearized_mbc(spec: ControllerSpec, model: Model) -> Controller:
    assert spec.mbc is not None
    P, D = MomentumController(model, spec.mbc).jacobians()
    return LinearController(-P, -D, name="linearized-mbc")


def _make_linear(spec: ControllerSpec, model: Model) -> Controller:
    assert spec.linear is not None
    i = spec.integral
    if i is None:
        return LinearController(spec.linear.P, spec.linear.D)
    return LinearController(
        spec.linear.P, spec.linear.D, KI=i.KI_nm_per_rad_s, state_limit=i.state_limit_rad_s,
        torque_limit=i.torque_limit_nm,
    )  # fmt: skip


kinds.register(kinds.ControllerKind("mbc", _make_mbc, "mbc", summary="the momentum-based controller (Eq. 15)"))
kinds.register(
    kinds.ControllerKind("linearized-mbc", _make_linearized_mbc, "mbc", summary="Eq. 16: the MBC's Jacobians")
)
kinds.register(kinds.ControllerKind("linear", _make_linear, "linear", summary="u = -P (q - q0) - D qdot (LQR)"))
kinds.register(kinds.ControllerKind("passive", lambda spec, model: PassiveController(), summary="no torque"))


def make_controller(spec: ControllerSpec, model: Model) -> Controller:
    """Instantiate the controller a spec describes, for a given model (its kind's ``make``).

    ``linearized-mbc`` becomes a :class:`LinearController` with the MBC's Eq. 16 Jacobians as its gains.

    Parameters
    ----------
    spec : ControllerSpec
        The controller's type and gains.
    model : Model
        The identified model; the MBC takes its momentum and gravity terms, and the linearised MBC its
        Jacobians at upright, from it (the linear and passive laws ignore it).
    """
    return kinds.get(spec.type).make(spec, model)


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
    by_artefact = kinds.of_artefact(artefacts.artefact_kind(p)) if artefacts.is_hdf5(p) else None
    if by_artefact is not None and by_artefact.from_artefact is not None:
        if overrides:
            raise config.ConfigError(
                f"{p}: overrides apply to a controller file, not to this {by_artefact.name} artefact"
            )
        return ControllerSpec(type=by_artefact.name, params=by_artefact.from_artefact(p))
    types = (artefacts.CONTROLLER_KIND, artefacts.SYNTHESIS_KIND, artefacts.DESIGN_KIND)
    data = artefacts.read_body(p, types, "spec_yaml")
    data = config.apply_overrides(data, overrides, str(p))
    if "params" in data:
        raise config.ConfigError(f"{p}: params: unknown key (a kind's parameters go in its own section)")
    kind = kinds.KINDS.get(str(data.get("type")))
    if kind is not None and kind.params is not None and kind.section is not None:
        if kind.section not in data:
            raise config.ConfigError(f"{p}: {kind.section}: required for type {kind.name!r}")
        data = dict(data)
        params: Any = config.from_section(kind.params, data.pop(kind.section), str(p), kind.section)
        data["params"] = kind.resolve(params, p.parent) if kind.resolve is not None else params
    return config.from_mapping(ControllerSpec, data, str(p))


def spec_to_mapping(spec: ControllerSpec) -> dict[str, Any]:
    """The spec as a plain mapping for a YAML body: ``type`` plus the sections that are set.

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
    if spec.integral is not None:
        out["integral"] = {k: v for k, v in to_mapping(spec.integral).items() if v is not None}
    if spec.third_condition is not None:
        out["third_condition"] = to_mapping(spec.third_condition)
    if spec.foot_in_momentum:
        out["foot_in_momentum"] = True
    kind = kinds.get(spec.type)
    if kind.params is not None and kind.section is not None:
        out[kind.section] = to_mapping(spec.params)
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


def made_for(path: str | Path) -> str | None:
    """The digest of the model a controller artefact was made on (synthesis, design, their YAML copies), or None.

    A hand-written controller file records none.

    Parameters
    ----------
    path : str or Path
        A controller artefact.
    """
    from orthosis_cli import resources
    from orthosis_cli.errors import OrthosisError

    try:
        p = resources.resolve(path)
        if artefacts.is_hdf5(p):
            with artefacts.open_h5(p) as fh:
                value = fh.attrs.get("model_sha256")
        else:
            prov = config.read_yaml(p).get("provenance")
            value = prov.get("model_sha256") if isinstance(prov, dict) else None
    except (OSError, ValueError, OrthosisError):
        return None  # the reader of the controller says what is wrong with the file
    return str(value) if value else None


def model_mismatch(path: str | Path, model: Model) -> str | None:
    """A warning line when the controller at ``path`` was made on another model than ``model``, else None.

    Parameters
    ----------
    path : str or Path
        The controller artefact.
    model : Model
        The model it is about to run on.
    """
    made = made_for(path)
    if made is None or made == model.digest():
        return None
    return (
        f"warning: {path} was made on another model (model_sha256 {made[:12]}..., this model "
        f"{model.digest()[:12]}...): its gains were chosen for that plant, not this one"
    )


def for_start(controller: Controller, x0: ArrayLike) -> Controller:
    """The law of one run from ``x0`` (6,): a start-dependent law's pick (a plan library's), else the law itself.

    Parameters
    ----------
    controller : Controller
        The law.
    x0 : array_like
        The run's initial state.
    """
    pick = getattr(controller, "for_start", None)
    return controller if pick is None else pick(x0)


# the kinds beyond the paper's, each in its module, register when it is imported
from orthosis_cli.control import library as _library  # noqa: E402,F401
from orthosis_cli.control import mpc as _mpc  # noqa: E402,F401
from orthosis_cli.control import tracking as _tracking  # noqa: E402,F401
