r"""The planar triple pendulum of Sect. 2.1: kinematics, dynamics and momentum.

Conventions (see ``docs`` in the README): joint angles are relative,
:math:`q_1` the ankle (shank from the horizontal x axis), :math:`q_2` the knee,
:math:`q_3` the hip; upright is :math:`q_0 = [\pi/2, 0, 0]`.  Gravity acts along
:math:`-y`.  Every function takes arrays with any leading batch shape ``(...,)``;
joint vectors have a trailing axis of length 3.

Two independent routes to the dynamics live here on purpose:

* :func:`regressor` is Eq. 1 of the paper, term by term, so that
  :math:`u = Y_n(q, \dot q, \ddot q)\,\Phi_n`;
* :func:`mass_matrix`, :func:`coriolis` and :func:`gravity` come from the
  Lagrangian written in absolute link angles, mapped to relative joints with
  :math:`M = T^\top M_{abs} T`.

The tests check that they agree, which pins the sign conventions of the paper.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[Any]


class Geometry(NamedTuple):
    """What the nominal dynamics need: Phi_1..Phi_6, L_1, L_2 and g."""

    phi: tuple[float, float, float, float, float, float]
    l1: float
    l2: float
    g: float


def as_array(x: ArrayLike) -> Array:
    """Float array; complex and object input are kept.

    Complex input keeps complex-step derivatives working; object arrays of CasADi symbols let
    ``savable``'s collocation build its constraints from these same equations.

    Parameters
    ----------
    x : array_like
        Anything :func:`numpy.asarray` accepts.
    """
    a = np.asarray(x)
    return a if np.iscomplexobj(a) or a.dtype == object else a.astype(float, copy=False)


def _split(q: ArrayLike) -> tuple[Array, Array, Array]:
    a = as_array(q)
    if a.shape[-1:] != (3,):
        raise ValueError(f"joint array must have a trailing axis of length 3, got shape {a.shape}")
    return a[..., 0], a[..., 1], a[..., 2]


def mass_matrix(geo: Geometry, q: ArrayLike) -> Array:
    """Joint-space mass matrix :math:`M(q)`, shape ``(..., 3, 3)``.

    Parameters
    ----------
    geo : Geometry
        Phi_1..Phi_6, the link lengths L_1, L_2 and g.
    q : array_like
        Joint angles [q_1, q_2, q_3], rad, shape (..., 3).
    """
    _p1, p2, p3, p4, p5, p6 = geo.phi
    _, q2, q3 = _split(q)
    m12 = geo.l1 * p3 * np.cos(q2)
    m13 = geo.l1 * p5 * np.cos(q2 + q3)
    m23 = geo.l2 * p5 * np.cos(q3)
    # M_rel[i, j] = sum_{a >= i, b >= j} M_abs[a, b]
    M33 = np.full_like(m12, p6)
    M23 = m23 + p6
    M13 = m13 + m23 + p6
    M22 = p4 + 2.0 * m23 + p6
    M12 = m12 + m13 + p4 + 2.0 * m23 + p6
    M11 = p2 + p4 + p6 + 2.0 * (m12 + m13 + m23)
    row1 = np.stack([M11, M12, M13], axis=-1)
    row2 = np.stack([M12, M22, M23], axis=-1)
    row3 = np.stack([M13, M23, M33], axis=-1)
    return np.stack([row1, row2, row3], axis=-2)


def coriolis(geo: Geometry, q: ArrayLike, qd: ArrayLike) -> Array:
    r"""Centrifugal and Coriolis torques :math:`h(q, \dot q)`, Nm, shape ``(..., 3)``.

    Parameters
    ----------
    geo : Geometry
        Phi_1..Phi_6, the link lengths L_1, L_2 and g.
    q, qd : array_like
        Joint angles (rad) and velocities (rad/s), shape (..., 3).
    """
    _, _p2, p3, _, p5, _ = geo.phi
    _, q2, q3 = _split(q)
    d1, d2, d3 = _split(qd)
    w1 = d1
    w2 = d1 + d2
    w3 = w2 + d3
    s2 = np.sin(q2)
    s3 = np.sin(q3)
    s23 = np.sin(q2 + q3)
    a = geo.l1 * p3
    b = geo.l1 * p5
    c = geo.l2 * p5
    # absolute-angle equations: h_i = sum_j P_ij sin(theta_i - theta_j) w_j^2
    h1 = -a * s2 * w2**2 - b * s23 * w3**2
    h2 = a * s2 * w1**2 - c * s3 * w3**2
    h3 = b * s23 * w1**2 + c * s3 * w2**2
    return np.stack([h1 + h2 + h3, h2 + h3, h3], axis=-1)


def gravity(geo: Geometry, q: ArrayLike) -> Array:
    """Gravity torques :math:`G(q)`, Nm, shape ``(..., 3)``; G_2, G_3 are Eq. 15's compensation.

    Parameters
    ----------
    geo : Geometry
        Phi_1..Phi_6, the link lengths L_1, L_2 and g.
    q : array_like
        Joint angles [q_1, q_2, q_3], rad, shape (..., 3).
    """
    p1, _, p3, _, p5, _ = geo.phi
    q1, q2, q3 = _split(q)
    g1 = geo.g * p1 * np.cos(q1)
    g2 = geo.g * p3 * np.cos(q1 + q2)
    g3 = geo.g * p5 * np.cos(q1 + q2 + q3)
    return np.stack([g1 + g2 + g3, g2 + g3, g3], axis=-1)


def regressor(geo: Geometry, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
    r"""Nominal regressor :math:`Y_n` of Eq. 1, shape ``(..., 3, 6)``: :math:`u = Y_n \Phi_n`.

    Uses L_1, L_2 and g from ``geo``, not its Phi.

    Parameters
    ----------
    geo : Geometry
        Phi_1..Phi_6, the link lengths L_1, L_2 and g.
    q, qd, qdd : array_like
        Joint angles (rad), velocities (rad/s) and accelerations (rad/s^2), shape (..., 3).
    """
    L1, L2, g = geo.l1, geo.l2, geo.g
    q1, q2, q3 = _split(q)
    d1, d2, d3 = _split(qd)
    a1, a2, a3 = _split(qdd)
    c1, s1 = np.cos(q1), np.sin(q1)
    c2, s2 = np.cos(q2), np.sin(q2)
    c3, s3 = np.cos(q3), np.sin(q3)
    c12 = np.cos(q1 + q2)
    c23, s23 = np.cos(q2 + q3), np.sin(q2 + q3)
    w3 = d1 + d2 + d3
    wd1 = a1
    wd2 = a1 + a2
    wd3 = a1 + a2 + a3
    Y13 = -L1 * s2 * d2**2 + g * c12 + 2 * L1 * a1 * c2 + L1 * a2 * c2 - 2 * L1 * s2 * d1 * d2
    Y23 = L1 * s2 * d1**2 + g * c12 + L1 * c2 * a1
    Y35 = s3 * (c2 * (L1 * d1**2 - g * s1) - s2 * (L1 * a1 + g * c1) + L2 * (d1 + d2) ** 2) + c3 * (
        c2 * (L1 * a1 + g * c1) + s2 * (L1 * d1**2 - g * s1) + L2 * (a1 + a2)
    )
    Y25 = Y35 + L2 * c3 * wd3 - L2 * s3 * w3**2
    Y15 = Y25 + L1 * c23 * wd3 - L1 * s23 * w3**2
    z = np.zeros_like(Y13)
    row1 = np.stack([g * c1, wd1, Y13, wd2, Y15, wd3], axis=-1)
    row2 = np.stack([z, z, Y23, wd2, Y25, wd3], axis=-1)
    row3 = np.stack([z, z, z, z, Y35, wd3], axis=-1)
    return np.stack([row1, row2, row3], axis=-2)


def solve3(M: Array, b: Array) -> Array:
    """Solve batched symmetric 3x3 systems in closed form (cofactors), ``(...,3,3)``, ``(...,3)``.

    Parameters
    ----------
    M : ndarray
        Symmetric matrices, shape (..., 3, 3); only the upper triangle is read.
    b : ndarray
        Right-hand sides, shape (..., 3), broadcasting with M's leading shape.

    Returns
    -------
    ndarray
        x with :math:`M x = b`, shape (..., 3).
    """
    a, bb, c = M[..., 0, 0], M[..., 0, 1], M[..., 0, 2]
    d, e = M[..., 1, 1], M[..., 1, 2]
    f = M[..., 2, 2]
    # cofactors of a symmetric matrix
    A = d * f - e * e
    B = c * e - bb * f
    C = bb * e - c * d
    D = a * f - c * c
    E = bb * c - a * e
    F = a * d - bb * bb
    det = a * A + bb * B + c * C
    x0 = (A * b[..., 0] + B * b[..., 1] + C * b[..., 2]) / det
    x1 = (B * b[..., 0] + D * b[..., 1] + E * b[..., 2]) / det
    x2 = (C * b[..., 0] + E * b[..., 1] + F * b[..., 2]) / det
    return np.stack([x0, x1, x2], axis=-1)


def link_rows(geo: Geometry, q: ArrayLike) -> Array:
    r"""Rows of Appendix 1's first line: :math:`L = \sum_k r_k(q)\,\omega_k`, shape ``(..., 3)``.

    Parameters
    ----------
    geo : Geometry
        Phi_1..Phi_6, the link lengths L_1, L_2 and g.
    q : array_like
        Joint angles [q_1, q_2, q_3], rad, shape (..., 3).
    """
    _, p2, p3, p4, p5, p6 = geo.phi
    _, q2, q3 = _split(q)
    c2, c3, c23 = np.cos(q2), np.cos(q3), np.cos(q2 + q3)
    r1 = p2 + geo.l1 * p3 * c2 + geo.l1 * p5 * c23
    r2 = p4 + geo.l1 * p3 * c2 + geo.l2 * p5 * c3
    r3 = p6 + geo.l1 * p5 * c23 + geo.l2 * p5 * c3
    return np.stack([r1, r2, r3], axis=-1)


def link_velocities(qd: ArrayLike) -> Array:
    """Absolute link angular velocities omega_k = sum_{j<=k} qdot_j, rad/s, shape (..., 3).

    Parameters
    ----------
    qd : array_like
        Relative joint velocities, rad/s, shape (..., 3).  Joint accelerations give the
        links' angular accelerations the same way.
    """
    return np.cumsum(as_array(qd), axis=-1)


def momentum(geo: Geometry, q: ArrayLike, qd: ArrayLike) -> tuple[Array, Array, Array]:
    r"""Angular momentum about the ankle and its nominal derivatives (Eq. 13-14).

    Returns :math:`(L, L', L'')` where :math:`L' = -g\,\sum m_k C_k\cdot\hat x` is the
    gravity moment and :math:`L''` its time derivative; each has shape (...), in
    kg m^2/s, Nm and Nm/s.

    Parameters
    ----------
    geo : Geometry
        Phi_1..Phi_6, the link lengths L_1, L_2 and g.
    q, qd : array_like
        Joint angles (rad) and velocities (rad/s), shape (..., 3).
    """
    p1, _, p3, _, p5, _ = geo.phi
    q1, q2, q3 = _split(q)
    w = link_velocities(qd)
    L = np.sum(link_rows(geo, q) * w, axis=-1)
    c1, c12, c123 = np.cos(q1), np.cos(q1 + q2), np.cos(q1 + q2 + q3)
    s1, s12, s123 = np.sin(q1), np.sin(q1 + q2), np.sin(q1 + q2 + q3)
    Lp = -geo.g * (p1 * c1 + p3 * c12 + p5 * c123)
    Lpp = geo.g * (w[..., 0] * s1 * p1 + w[..., 1] * s12 * p3 + w[..., 2] * s123 * p5)
    return L, Lp, Lpp


def momentum_rate(geo: Geometry, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
    r"""Exact :math:`dL/dt` about the ankle from kinematics (the planar form of Eq. 7), Nm, shape (...).

    Parameters
    ----------
    geo : Geometry
        Phi_1..Phi_6, the link lengths L_1, L_2 and g.
    q, qd, qdd : array_like
        Joint angles (rad), velocities (rad/s) and accelerations (rad/s^2), shape (..., 3).
    """
    _, _, p3, _, p5, _ = geo.phi
    _, q2, q3 = _split(q)
    _, d2, d3 = _split(qd)
    w = link_velocities(qd)
    wd = link_velocities(qdd)
    rows = link_rows(geo, q)
    s2, s3, s23 = np.sin(q2), np.sin(q3), np.sin(q2 + q3)
    # time derivatives of the cosines in link_rows
    dc2 = -s2 * d2
    dc3 = -s3 * d3
    dc23 = -s23 * (d2 + d3)
    dr1 = geo.l1 * p3 * dc2 + geo.l1 * p5 * dc23
    dr2 = geo.l1 * p3 * dc2 + geo.l2 * p5 * dc3
    dr3 = geo.l1 * p5 * dc23 + geo.l2 * p5 * dc3
    drows = np.stack([dr1, dr2, dr3], axis=-1)
    return np.sum(rows * wd + drows * w, axis=-1)


def weighted_com(geo: Geometry, q: ArrayLike) -> Array:
    """:math:`\\sum_k m_k C_k = \\Phi_1 e_1 + \\Phi_3 e_2 + \\Phi_5 e_3`, shape ``(..., 2)`` (kg m).

    :math:`e_k` is the unit vector along link k; x and y are relative to the ankle.

    Parameters
    ----------
    geo : Geometry
        Phi_1..Phi_6, the link lengths L_1, L_2 and g.
    q : array_like
        Joint angles [q_1, q_2, q_3], rad, shape (..., 3).
    """
    p1, _, p3, _, p5, _ = geo.phi
    q1, q2, q3 = _split(q)
    t2 = q1 + q2
    t3 = t2 + q3
    x = p1 * np.cos(q1) + p3 * np.cos(t2) + p5 * np.cos(t3)
    y = p1 * np.sin(q1) + p3 * np.sin(t2) + p5 * np.sin(t3)
    return np.stack([x, y], axis=-1)


def weighted_com_acceleration(geo: Geometry, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
    r""":math:`\dot P = \frac{d^2}{dt^2}\sum_k m_k C_k`, shape ``(..., 2)`` (N).

    Parameters
    ----------
    geo : Geometry
        Phi_1..Phi_6, the link lengths L_1, L_2 and g.
    q, qd, qdd : array_like
        Joint angles (rad), velocities (rad/s) and accelerations (rad/s^2), shape (..., 3).
    """
    p1, _, p3, _, p5, _ = geo.phi
    q1, q2, q3 = _split(q)
    theta = np.stack([q1, q1 + q2, q1 + q2 + q3], axis=-1)
    w = link_velocities(qd)
    wd = link_velocities(qdd)
    coef = np.array([p1, p3, p5])
    c, s = np.cos(theta), np.sin(theta)
    ax = np.sum(coef * (-s * wd - c * w**2), axis=-1)
    ay = np.sum(coef * (c * wd - s * w**2), axis=-1)
    return np.stack([ax, ay], axis=-1)


def kinetic_energy(geo: Geometry, q: ArrayLike, qd: ArrayLike) -> Array:
    r"""Kinetic energy :math:`\tfrac12 \dot q^\top M(q)\,\dot q`, J, shape (...).

    Parameters
    ----------
    geo : Geometry
        Phi_1..Phi_6, the link lengths L_1, L_2 and g.
    q, qd : array_like
        Joint angles (rad) and velocities (rad/s), shape (..., 3).
    """
    M = mass_matrix(geo, q)
    v = as_array(qd)
    return 0.5 * np.einsum("...i,...ij,...j->...", v, M, v)


def potential_energy(geo: Geometry, q: ArrayLike) -> Array:
    """Gravitational potential energy, zero with every centre of mass at ankle height, J, shape (...).

    Parameters
    ----------
    geo : Geometry
        Phi_1..Phi_6, the link lengths L_1, L_2 and g.
    q : array_like
        Joint angles [q_1, q_2, q_3], rad, shape (..., 3).
    """
    return geo.g * weighted_com(geo, q)[..., 1]


def joint_positions(geo: Geometry, q: ArrayLike, l3: float) -> Array:
    """Ankle, knee, hip and head positions, shape ``(..., 4, 2)`` (for plots).

    Positions are (x, y) in m with the ankle at the origin.

    Parameters
    ----------
    geo : Geometry
        Phi_1..Phi_6, the link lengths L_1, L_2 and g.
    q : array_like
        Joint angles [q_1, q_2, q_3], rad, shape (..., 3).
    l3 : float
        Length of the third segment, hip to head (the trunk), m.
    """
    q1, q2, q3 = _split(q)
    th = np.stack([q1, q1 + q2, q1 + q2 + q3], axis=-1)
    lengths = np.array([geo.l1, geo.l2, l3])
    seg = lengths * np.stack([np.cos(th), np.sin(th)], axis=-1).swapaxes(-1, -2)
    pts = np.cumsum(seg.swapaxes(-1, -2), axis=-2)
    zero = np.zeros((*pts.shape[:-2], 1, 2))
    return np.concatenate([zero, pts], axis=-2)
