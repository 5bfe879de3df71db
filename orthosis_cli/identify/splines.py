r"""Smoothing splines with MATLAB ``csaps`` semantics (the paper's smoothing parameter p).

MATLAB's ``csaps(x, y, p)`` returns the natural cubic spline :math:`f` that minimises

.. math::

    p \sum_i w_i\,(y_i - f(x_i))^2 + (1 - p) \int f''(x)^2\,dx ,

with unit weights by default.  SciPy's :func:`scipy.interpolate.make_smoothing_spline`
minimises :math:`\sum_i w_i (y_i - f(x_i))^2 + \lambda \int f''^2` over the same
natural cubic splines.  Dividing the first objective by :math:`p` gives the second, so

.. math::

    \lambda = \frac{1 - p}{p}.

``p = 1`` is interpolation (:math:`\lambda = 0`, a natural cubic interpolant);
``p -> 0`` tends to the least-squares straight line.  The result depends on the
units of x (here seconds): on a uniform grid of step :math:`h` the spline acts as a
low-pass filter with gain :math:`1 / (1 + \lambda h \omega^4)`, so the paper's
p = 1 - 1e-8 at the rig's 500 Hz keeps motion up to about 75 Hz and p = 0.99 up to
about 2.4 Hz.  The mapping is tested against the independent ``csaps`` package and
against a dense linear-algebra (Reinsch) construction.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BSpline, CubicSpline, make_smoothing_spline

Array = NDArray[Any]


def csaps_lambda(p: float) -> float:
    """SciPy's :math:`\\lambda` for MATLAB's smoothing parameter p (0 < p <= 1).

    Parameters
    ----------
    p : float
        The csaps smoothing parameter, in (0, 1]; anything else raises ``ValueError``.
    """
    if not (0.0 < p <= 1.0) or not math.isfinite(p):
        raise ValueError(f"smoothing parameter p must lie in (0, 1], got {p}")
    # 1 - p is computed exactly for p close to 1 only if p was given as such; keep the formula
    return (1.0 - p) / p


def cutoff_hz(p: float, dt: float) -> float:
    """Frequency (Hz) where the spline's gain on a uniform grid of step ``dt`` falls to 1/2; inf for p = 1.

    Parameters
    ----------
    p : float
        The csaps smoothing parameter, in (0, 1].
    dt : float
        The sample step, s.
    """
    lam = csaps_lambda(p)
    if lam == 0.0:
        return math.inf
    return float((1.0 / (lam * dt)) ** 0.25 / (2 * math.pi))


class SmoothingSpline:
    """A csaps-style smoothing spline of y(t) with its first and second derivatives.

    Calling it as ``spline(t, nu)`` evaluates the ``nu``-th derivative at ``t``.

    Parameters
    ----------
    t : array_like
        Sample times, s, shape (N,), strictly increasing.
    y : array_like
        The samples, shape (N,).
    p : float
        The csaps smoothing parameter, in (0, 1]; p = 1 gives the natural cubic interpolant.
    weights : array_like, optional
        Weights :math:`w_i` of the squared errors, shape (N,); unit weights when omitted, unused when p = 1.
    """

    def __init__(self, t: ArrayLike, y: ArrayLike, p: float, weights: ArrayLike | None = None) -> None:
        x = np.asarray(t, dtype=float)
        yy = np.asarray(y, dtype=float)
        lam = csaps_lambda(p)
        self.p = p
        self.lam = lam
        self._spline: BSpline | CubicSpline
        if lam == 0.0:
            self._spline = CubicSpline(x, yy, bc_type="natural", axis=0)
        else:
            w = None if weights is None else np.asarray(weights, dtype=float)
            self._spline = make_smoothing_spline(x, yy, w=w, lam=lam)

    def __call__(self, t: ArrayLike, nu: int = 0) -> Array:
        """The spline's ``nu``-th derivative at times ``t``."""
        return np.asarray(self._spline(np.asarray(t, dtype=float), nu))

    def derivatives(self, t: ArrayLike) -> tuple[Array, Array, Array]:
        """(f, f', f'') at t.

        Parameters
        ----------
        t : array_like
            Where to evaluate them, s, any shape.
        """
        return self(t, 0), self(t, 1), self(t, 2)
