r"""Closed-loop linearisation about upright at rest (Sect. 3.1, Appendix 2).

The plant of Fig. 8 is the triple pendulum with the foot torque :math:`u_1 =
-M_a`, the non-nominal damping and the controller on knee and hip.  About
:math:`q_0` with :math:`\dot q = 0`:

.. math::

    A = \begin{bmatrix} 0 & I_3 \\ \hat K & \hat D \end{bmatrix},\quad
    \hat K = M^{-1}\left(-\partial G/\partial q - k_a e_1 e_1^\top + B P\right),\quad
    \hat D = M^{-1}\left(-F + B D\right)

with :math:`B = [0; I_2]`, :math:`k_a = dM_a/d\theta` at the zero-moment angle,
and :math:`F` the linearised friction.  Because :math:`A` is affine in
:math:`P, D`, and those are affine in the MBC gains (Eq. 16), :math:`A` is
affine in the gains: :class:`LinearPlant` is built once per model.

How friction enters :math:`F` is a named choice (:data:`FRICTION_MODES`):

``viscous`` (default)
    ankle :math:`(d_{ap}+d_{ad})/2` (the switch sits at upright), knee and hip
    :math:`d_k, d_h`.  Coulomb friction has no small-signal slope, so it is left out.
``smoothed``
    as ``viscous`` plus the slope of the smoothed Coulomb term,
    :math:`c/(2w)` with the sgn width :math:`w`.
``paper``
    knee and hip damping :math:`c_k, c_h` in place of :math:`d_k, d_h`: what
    Table 7's constant columns imply the paper did.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.control.controllers import MBC_GAIN_NAMES, mbc_basis
from orthosis_cli.model import Q0, Model
from orthosis_cli.model.friction import ankle_damping_coefficient
from orthosis_cli.model.pendulum import link_rows

Array = NDArray[Any]

FRICTION_MODES = ("viscous", "smoothed", "paper")


def linear_friction(model: Model, mode: str = "viscous") -> Array:
    """Diagonal friction damping F (3x3) used in the linearisation.

    Entries in Nm s/rad: the ankle's smooth damping coefficient at upright, then knee and hip as
    ``mode`` says (see the module docstring).

    Parameters
    ----------
    model : Model
        The identified model; supplies the damping and Coulomb coefficients, the ankle's
        switch and the sgn smoothing width.
    mode : str
        One of :data:`FRICTION_MODES`: ``viscous``, ``smoothed`` or ``paper``.
    """
    if mode not in FRICTION_MODES:
        raise ValueError(f"friction mode must be one of {', '.join(FRICTION_MODES)}, got {mode!r}")
    fr = model.params.friction
    asm = model.params.assumptions
    da = float(ankle_damping_coefficient(fr, asm, Q0[0], smooth=True))
    if mode == "paper":
        dk, dh = fr.knee_coulomb_nm, fr.hip_coulomb_nm
    else:
        dk, dh = fr.knee_viscous_nm_s_per_rad, fr.hip_viscous_nm_s_per_rad
        if mode == "smoothed":
            w = asm.sign_smoothing_rad_per_s
            dk += fr.knee_coulomb_nm / (2.0 * w)
            dh += fr.hip_coulomb_nm / (2.0 * w)
    return np.diag([da, dk, dh])


@dataclass(frozen=True)
class LinearPlant:
    """The open-loop pieces of A: ``Kq = M^-1(-dG/dq - k_a e1 e1^T)``, ``Kd = -M^-1 F``, ``B = M^-1[:, 1:]``."""

    Minv: Array
    Kq: Array
    Kd: Array
    B: Array
    friction_mode: str

    def closed_loop(self, P: ArrayLike, D: ArrayLike) -> Array:
        r"""The 6x6 state matrix for controller Jacobians P, D (2x3 each, Eq. 20).

        Parameters
        ----------
        P : array_like
            :math:`\partial K/\partial q`, Nm/rad, shape (2, 3), or a stack (..., 2, 3) for a stack of A.
        D : array_like
            :math:`\partial K/\partial\dot q`, Nm s/rad, shape like ``P``.
        """
        Pm = np.asarray(P, dtype=float)
        Dm = np.asarray(D, dtype=float)
        A = np.zeros((*Pm.shape[:-2], 6, 6))
        A[..., :3, 3:] = np.eye(3)
        A[..., 3:, :3] = self.Kq + self.B @ Pm
        A[..., 3:, 3:] = self.Kd + self.B @ Dm
        return A


def augmented_closed_loop(plant: LinearPlant, P: ArrayLike, D: ArrayLike, KI: ArrayLike, cols: Sequence[int]) -> Array:
    r"""The closed loop with integrator states: :math:`(6 + n) \times (6 + n)` for n integrated errors.

    With :math:`u = P\,\delta q + D\,\dot q + K_I z` and :math:`\dot z_j = \delta q_{c_j}` for the
    integrated joints :math:`c_j` (``cols``), the state :math:`[\delta q, \dot q, z]` has

    .. math::

        A = \begin{bmatrix} 0 & I & 0 \\ K_q + B P & K_d + B D & B K_I^{(c)} \\ S & 0 & 0 \end{bmatrix}

    with :math:`S` the rows of the identity picked by ``cols``.  Stability and J (Eq. 18) of a law with
    integral action are those of this matrix: its integrators must settle too.

    Parameters
    ----------
    plant : LinearPlant
        The open-loop pieces.
    P, D : array_like
        The law's Jacobians (Eq. 20), 2x3 each.
    KI : array_like
        The integral gains in the engine's form, 2x3 (:math:`u \mathrel{+}= K_I z`).
    cols : sequence of int
        The joints whose errors are integrated (MBC: ankle and knee, 0 and 1; linear law: 1 and 2).
    """
    n = len(cols)
    A = np.zeros((6 + n, 6 + n))
    A[:6, :6] = plant.closed_loop(P, D)
    Ki = np.asarray(KI, dtype=float).reshape(2, 3)[:, list(cols)]
    A[3:6, 6:] = plant.B @ Ki
    for j, c in enumerate(cols):
        A[6 + j, c] = 1.0
    return A


def linear_plant(model: Model, friction_mode: str = "viscous", foot: bool = True) -> LinearPlant:
    """The open-loop pieces of A about upright at rest: pendulum, foot stiffness and linearised friction.

    Parameters
    ----------
    model : Model
        The identified model.
    friction_mode : str
        How friction enters, one of :data:`FRICTION_MODES` (see :func:`linear_friction`).
    foot : bool
        Whether the foot's stiffness acts (``plant.ankle_stiffness``); without it, the pendulum of
        Sect. 6's fifth limitation, balanced by the actuators alone.
    """
    M = model.mass_matrix(Q0)
    Minv = np.linalg.inv(M)
    stiff = np.zeros((3, 3))
    if foot:
        stiff[0, 0] = float(model.ankle.torque_slope(Q0[0]))  # du1/dq1 = -k_a
    Kq = Minv @ (-model.gravity_jacobian_upright() + stiff)
    Kd = -Minv @ linear_friction(model, friction_mode)
    return LinearPlant(Minv=Minv, Kq=Kq, Kd=Kd, B=Minv[:, 1:], friction_mode=friction_mode)


@dataclass(frozen=True)
class AffineClosedLoop:
    r"""A(k) = A_0 + sum_i k_i A_i for the eight MBC gains, with P(k), D(k) alongside.

    One objective evaluation is then a tensor contraction and one 6x6
    eigenvalue problem (Appendix 2: the entries of :math:`\hat K, \hat D` are
    affine in the gains).
    """

    A0: Array
    Ak: Array
    P0: Array
    Pk: Array
    D0: Array
    Dk: Array

    def matrices(self, k: ArrayLike) -> tuple[Array, Array, Array]:
        """A (6x6), P and D (2x3 each) for the gains k.

        Parameters
        ----------
        k : array_like
            The eight MBC gains in the order of :data:`MBC_GAIN_NAMES`, shape (8,), or a batch
            (..., 8) giving batches of the matrices.
        """
        kv = np.asarray(k, dtype=float)
        A = self.A0 + np.tensordot(kv, self.Ak, 1)
        P = self.P0 + np.tensordot(kv, self.Pk, 1)
        D = self.D0 + np.tensordot(kv, self.Dk, 1)
        return A, P, D


def mbc_affine(
    model: Model, friction_mode: str = "viscous", foot: bool = True, foot_in_momentum: bool = False
) -> AffineClosedLoop:
    """The MBC's closed loop as an affine map of its eight gains (Appendix 2), built once per model.

    Parameters
    ----------
    model : Model
        The identified model.
    friction_mode : str
        How friction enters, one of :data:`FRICTION_MODES` (see :func:`linear_friction`).
    foot : bool
        Whether the foot's stiffness acts on the plant.
    foot_in_momentum : bool
        Whether the MBC's momentum terms include the foot's torque (:func:`mbc_basis`).
    """
    plant = linear_plant(model, friction_mode, foot)
    P0, Pk, D0, Dk = mbc_basis(model, foot_in_momentum)
    A0 = plant.closed_loop(P0, D0)
    # A is affine in (P, D), so each gain's matrix is the response to its basis minus A0's P/D part
    Z = np.zeros((2, 3))
    Aplant = plant.closed_loop(Z, Z)
    Ak = plant.closed_loop(Pk, Dk) - Aplant
    return AffineClosedLoop(A0=A0, Ak=Ak, P0=P0, Pk=Pk, D0=D0, Dk=Dk)


def table7(model: Model, friction_mode: str = "paper") -> dict[str, dict[str, float]]:
    """Appendix 2 / Table 7: each entry of K-hat and D-hat as constant + gain multipliers.

    Keys ``k11`` .. ``k33`` and ``d11`` .. ``d33``; each entry maps ``constant`` and the gains with a
    non-zero multiplier (by the names of :data:`MBC_GAIN_NAMES`) to their values.

    Parameters
    ----------
    model : Model
        The identified model.
    friction_mode : str
        How friction enters (:data:`FRICTION_MODES`); ``paper`` reproduces Table 7's constant columns.
    """
    aff = mbc_affine(model, friction_mode)
    out: dict[str, dict[str, float]] = {}
    for i in range(3):
        for j in range(3):
            for label, r, c in (("k", 3 + i, j), ("d", 3 + i, 3 + j)):
                entry = {"constant": float(aff.A0[r, c])}
                for n, name in enumerate(MBC_GAIN_NAMES):
                    v = float(aff.Ak[n, r, c])
                    if v != 0.0:
                        entry[name] = v
                out[f"{label}{i + 1}{j + 1}"] = entry
    return out


def nullspace_ratios(model: Model) -> tuple[float, float]:
    r"""Appendix 1: velocity ratios :math:`\dot q_2/\dot q_1`, :math:`\dot q_3/\dot q_1` with L = L'' = 0 at upright.

    Parameters
    ----------
    model : Model
        The identified model: Phi_1, Phi_3, Phi_5 and g, and the link rows of L at upright.
    """
    p1, _, p3, _, p5, _ = model.geometry.phi
    r_L = link_rows(model.geometry, Q0)
    r_Lpp = model.g * np.array([p1, p3, p5])
    n = np.cross(r_L, r_Lpp)  # link-velocity null vector (omega_1, omega_2, omega_3)
    qd = np.array([n[0], n[1] - n[0], n[2] - n[1]])
    return float(qd[1] / qd[0]), float(qd[2] / qd[0])
