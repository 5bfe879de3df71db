r"""The computed zero-moment point (Sect. 2.2, Eq. 2-7) in the sagittal plane.

With the ankle at the origin and the ground a distance :math:`h` below it, the
net ground reaction is :math:`f = \dot P - m g` and its moment about the ankle is
:math:`\tau = \dot L - L'` (Eq. 7 minus the gravity moment).  Eq. 5 with the
ground normal :math:`n = \hat y` then gives the contact point

.. math::  x_p = \frac{\tau - h\,\dot P_x}{\dot P_y + m g}.

The person faces :math:`-x`, so the ZMP is reported anterior-positive:
:math:`\mathrm{zmp} = -x_p`.  The mass :math:`m` is the mass the feet carry; the
extra mass above the pendulum's own (when configured) is taken to sit at rest
above the ankle, so it adds weight but no momentum.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.model.pendulum import as_array

Array = NDArray[Any]


def zmp_from_wrench(ankle_moment: ArrayLike, dP: ArrayLike, mass: float, g: float, ankle_height: float) -> Array:
    """Anterior-positive ZMP (m) from the ground moment about the ankle and :math:`\\dot P` (..., 2).

    Parameters
    ----------
    ankle_moment : array_like
        The ground reaction's moment about the ankle, :math:`\\tau = \\dot L - L'`, Nm, shape (...).
    dP : array_like
        Rate of change of linear momentum :math:`\\dot P = [\\dot P_x, \\dot P_y]`, N, shape (..., 2).
    mass : float
        The mass :math:`m` the feet carry, kg.
    g : float
        Gravitational acceleration, m/s^2.
    ankle_height : float
        Height :math:`h` of the ankle above the ground, m.
    """
    tau = as_array(ankle_moment)
    dPa = as_array(dP)
    fx = dPa[..., 0]
    fy = dPa[..., 1] + mass * g
    return -(tau - ankle_height * fx) / fy


def in_support(zmp: ArrayLike, heel: float, toe: float) -> NDArray[np.bool_]:
    """Whether the ZMP lies in the support region ``heel <= zmp <= toe``.

    Parameters
    ----------
    zmp : array_like
        Anterior-positive ZMP, m from the ankle, any shape.
    heel, toe : float
        Rear and front edges of the support region, m, anterior-positive.
    """
    z = np.asarray(zmp, dtype=float)
    return (z >= heel) & (z <= toe)
