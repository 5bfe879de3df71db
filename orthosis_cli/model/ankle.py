r"""Prosthetic-foot stiffness (Sect. 2.3, Eq. 8) and its place in the joint frame.

Eq. 8 as printed uses :math:`\theta_d` in both terms; Table 3 lists
:math:`\theta_p`, and Appendix 2 is only reproduced with it in the plantarflexion
term:

.. math::

    M_a(\theta) = (1 - S)\,k_p(\theta - \theta_p) + S\,k_d(\theta - \theta_d),
    \qquad S = S_\beta(\theta - \theta_0) = \frac{1}{1 + e^{-(\theta-\theta_0)/\beta}}

Upright (:math:`q_1 = \pi/2`) is the foot's zero-moment angle :math:`\theta^*`,
so :math:`\theta = (q_1 - \pi/2) + \theta^*`.  The foot's torque on the shank is
restoring: :math:`u_1 = -M_a(\theta)`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.errors import ModelError
from orthosis_cli.model.params import AnkleStiffness
from orthosis_cli.model.pendulum import as_array

Array = NDArray[Any]


def sigmoid(x: ArrayLike, width: float) -> Array:
    """The logistic switch :math:`S_w(x) = 1 / (1 + e^{-x/w})`, overflow-safe.

    Parameters
    ----------
    x : array_like
        Where to evaluate it, any shape.
    width : float
        The transition width :math:`w > 0`, in the units of ``x``.
    """
    z = as_array(x) / width
    return 0.5 * (1.0 + np.tanh(0.5 * z))


def smooth_sign(x: ArrayLike, width: float) -> Array:
    """The paper's sgn approximation :math:`2 S_w(x) - 1` (equal to tanh(x / 2w)).

    Parameters
    ----------
    x : array_like
        Where to evaluate it (a joint velocity, rad/s, in Eq. 10 and 12), any shape.
    width : float
        The smoothing width :math:`w > 0`, in the units of ``x``.
    """
    return np.tanh(0.5 * as_array(x) / width)


def moment(p: AnkleStiffness, theta: ArrayLike) -> Array:
    """:math:`M_a(\\theta)` of Eq. 8 (theta_p in the plantarflexion term), Nm.

    Parameters
    ----------
    p : AnkleStiffness
        The foot's parameters (Table 3).
    theta : array_like
        Foot angle :math:`\\theta`, rad, any shape.
    """
    th = as_array(theta)
    S = sigmoid(th - p.theta_0_rad, p.beta_rad)
    return (1.0 - S) * p.k_p_nm_per_rad * (th - p.theta_p_rad) + S * p.k_d_nm_per_rad * (th - p.theta_d_rad)


def stiffness(p: AnkleStiffness, theta: ArrayLike) -> Array:
    """The foot's tangent stiffness :math:`dM_a/d\\theta` of Eq. 8, Nm/rad.

    Parameters
    ----------
    p : AnkleStiffness
        The foot's parameters (Table 3).
    theta : array_like
        Foot angle :math:`\\theta`, rad, any shape.
    """
    th = as_array(theta)
    S = sigmoid(th - p.theta_0_rad, p.beta_rad)
    dS = S * (1.0 - S) / p.beta_rad
    kp, kd = p.k_p_nm_per_rad, p.k_d_nm_per_rad
    return (1.0 - S) * kp + S * kd + dS * (kd * (th - p.theta_d_rad) - kp * (th - p.theta_p_rad))


def zero_moment_angle(p: AnkleStiffness) -> float:
    """The angle :math:`\\theta^*` with :math:`M_a(\\theta^*) = 0` (upright stance), rad.

    It is the first sign change of Eq. 8 from 0.5 rad below the smallest of theta_p,
    theta_d and theta_0 to 0.5 rad above the largest.

    Parameters
    ----------
    p : AnkleStiffness
        The foot's parameters (Table 3).

    Raises
    ------
    ModelError
        If Eq. 8 changes sign nowhere on that grid.
    """
    lo = min(p.theta_p_rad, p.theta_d_rad, p.theta_0_rad) - 0.5
    hi = max(p.theta_p_rad, p.theta_d_rad, p.theta_0_rad) + 0.5
    grid = np.linspace(lo, hi, 2001)
    vals = moment(p, grid)
    sign_change = np.nonzero(np.diff(np.sign(vals)) != 0)[0]
    if sign_change.size == 0:
        raise ModelError("ankle_stiffness: Eq. 8 has no zero-moment angle near theta_p/theta_d; check the parameters")
    i = int(sign_change[0])
    # bisection to the last bit of the bracket, rather than scipy.optimize.brentq: importing scipy.optimize
    # costs 0.3 s of every command's start-up, and every command builds a model
    a, b = float(grid[i]), float(grid[i + 1])
    fa = float(moment(p, a))
    while True:
        mid = 0.5 * (a + b)
        if mid in (a, b):
            break
        fm = float(moment(p, mid))
        if fm == 0.0:
            return mid
        if (fm < 0.0) == (fa < 0.0):
            a, fa = mid, fm
        else:
            b = mid
    return a if abs(fa) <= abs(float(moment(p, b))) else b


class Ankle:
    """The foot attached at the ankle joint: Eq. 8 expressed in terms of q_1."""

    def __init__(self, params: AnkleStiffness) -> None:
        self.params = params
        self.theta_star = zero_moment_angle(params)
        self.upright_stiffness = float(stiffness(params, self.theta_star))
        if not (self.upright_stiffness > 0 and math.isfinite(self.upright_stiffness)):
            raise ModelError("ankle_stiffness: the foot is not stiff at its zero-moment angle")

    def angle(self, q1: ArrayLike) -> Array:
        """Foot angle theta of Eq. 8 (rad) for ankle joint angle q_1: :math:`q_1 - \\pi/2 + \\theta^*`.

        Parameters
        ----------
        q1 : array_like
            Ankle joint angle, rad (pi/2 upright), any shape.
        """
        return as_array(q1) - math.pi / 2 + self.theta_star

    def torque(self, q1: ArrayLike) -> Array:
        """Torque the foot puts on the shank, :math:`u_1 = -M_a(\\theta)`, Nm.

        Parameters
        ----------
        q1 : array_like
            Ankle joint angle, rad (pi/2 upright), any shape.
        """
        return -moment(self.params, self.angle(q1))

    def torque_slope(self, q1: ArrayLike) -> Array:
        """:math:`du_1/dq_1`, Nm/rad (negative: the foot is restoring).

        Parameters
        ----------
        q1 : array_like
            Ankle joint angle, rad (pi/2 upright), any shape.
        """
        return -stiffness(self.params, self.angle(q1))
