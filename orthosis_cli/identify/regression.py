r"""Linear least squares for Eq. 9 and Eq. 10, with standard errors and conditioning.

For :math:`u = Y\Phi + e` the estimate is :math:`\hat\Phi = \arg\min \|u - Y\Phi\|^2`,
the residual variance :math:`\hat\sigma^2 = \|u - Y\hat\Phi\|^2 / (n - k)` and the
covariance :math:`\hat\sigma^2 (Y^\top Y)^{-1}`.  The residuals of spline-smoothed
data are correlated in time, so these standard errors are a lower bound on the
true scatter (the noise sweep shows the real spread).

Two condition numbers are reported: that of Y as it stands (depends on units) and
that of Y with unit-norm columns, which measures how well the parameters are
separated whatever their units.  The second is checked against a configurable limit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.config import FieldError
from orthosis_cli.errors import DataError

Array = NDArray[Any]
T = TypeVar("T")


def physical(build: Callable[[], T], source: str) -> T:
    """Build a parameter set; an unphysical estimate (negative inertia...) becomes a DataError naming the data.

    Parameters
    ----------
    build : callable
        Takes no arguments and constructs the parameter set; its validation raises ``FieldError``.
    source : str
        The data file, named in the error.
    """

    try:
        return build()
    except FieldError as exc:
        raise DataError(
            f"{source}: identified {exc.key} is not physical ({exc.message}); the data do not determine it"
        ) from None


@dataclass(frozen=True)
class Fit:
    """A least-squares fit of :math:`u = Y\\Phi`, with its statistics.

    Attributes
    ----------
    phi : ndarray
        The estimate :math:`\\hat\\Phi`, shape (k,).
    standard_errors : ndarray
        One-sigma standard errors of ``phi``, shape (k,).
    covariance : ndarray
        :math:`\\hat\\sigma^2 (Y^\\top Y)^{-1}`, shape (k, k).
    residuals : ndarray
        :math:`u - Y\\hat\\Phi`, shape (n,).
    rms : float
        RMS of the residuals, in the units of u.
    condition_number, condition_number_scaled : float
        Condition numbers of Y as it stands and with unit-norm columns.
    """

    phi: Array
    standard_errors: Array
    covariance: Array
    residuals: Array
    rms: float
    condition_number: float
    condition_number_scaled: float


def condition_numbers(Y: Array) -> tuple[float, float]:
    """Condition numbers of Y as it stands and with unit-norm columns (see the module docstring).

    Parameters
    ----------
    Y : ndarray
        A regressor or Jacobian, shape (n, k).

    Returns
    -------
    raw, scaled : float
        Ratios of the largest to the smallest singular value; inf when the smallest is zero, and
        ``scaled`` is inf as well when a column of Y is zero.
    """
    s = np.linalg.svd(Y, compute_uv=False)
    raw = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    norms = np.linalg.norm(Y, axis=0)
    if np.any(norms == 0):
        return raw, float("inf")
    ss = np.linalg.svd(Y / norms, compute_uv=False)
    scaled = float(ss[0] / ss[-1]) if ss[-1] > 0 else float("inf")
    return raw, scaled


def _weak_terms_hint(Y: Array, names: list[str], max_condition: float) -> str:
    """Which parameters the data leave undetermined, for the error message.

    Columns that are (numerically) zero are named as such.  Otherwise the right
    singular vectors of the unit-norm regressor whose singular values fall below
    the limit are the undetermined combinations; the parameters with a large
    share in them (|v_i| > 0.3) are named.  A locked joint's columns come out of
    the splines tiny but not exactly zero, so a relative test is needed.
    """
    norms = np.linalg.norm(Y, axis=0)
    zero = norms <= 1e-9 * max(float(norms.max()), 1e-300)
    if np.any(zero):
        # at most four named, as below: with every column zero the list alone was 300 characters (make fuzz)
        listed = [names[i] for i in np.flatnonzero(zero)]
        more = f" and {len(listed) - 4} more" if len(listed) > 4 else ""
        return f" (column(s) {', '.join(listed[:4])}{more} are zero)"
    _, ss, vt = np.linalg.svd(Y / norms, full_matrices=False)
    weak = vt[ss < ss[0] / max_condition]
    if weak.size == 0:
        return ""
    # the largest shares first, at most four named: the line stays short when most terms are involved
    share = np.abs(weak).max(axis=0)
    involved = [int(i) for i in np.argsort(-share) if share[i] > 0.3]
    if not involved:
        return ""
    shown = ", ".join(names[i] for i in involved[:4])
    more = f" and {len(involved) - 4} more" if len(involved) > 4 else ""
    return f" (least determined: {shown}{more})"


def least_squares(Y: Array, u: Array, *, names: list[str], source: str, max_condition: float) -> Fit:
    """Solve u = Y Phi; refuse a regressor whose scaled condition number exceeds ``max_condition``.

    Parameters
    ----------
    Y : ndarray
        The regressor, shape (n, k), with n > k.
    u : ndarray
        The measured torques, shape (n,).
    names : list of str
        The k parameter names, for the error message.
    source : str
        The data file, named in the error.
    max_condition : float
        The largest condition number of Y with unit-norm columns accepted.

    Raises
    ------
    DataError
        If n <= k, or if Y is too ill-conditioned; the message names the least determined parameters.
    """
    n, k = Y.shape
    if n <= k:
        raise DataError(f"{source}: {n} equations for {k} unknowns; more samples are needed")
    raw, scaled = condition_numbers(Y)
    if not scaled <= max_condition:
        # the least determined terms when the SVD names them, else every term: one short line either way
        hint = _weak_terms_hint(Y, names, max_condition) or f" (terms: {', '.join(names)})"
        raise DataError(
            f"{source}: regressor too ill-conditioned to identify its {k} terms: condition number "
            f"{scaled:.3g} (unit-norm columns) > max_condition = {max_condition:.3g}{hint}; "
            "the data do not excite them"
        )
    # column scaling makes the solve well behaved whatever the units
    norms = np.linalg.norm(Y, axis=0)
    Ys = Y / norms
    phis, *_ = np.linalg.lstsq(Ys, u, rcond=None)
    phi = phis / norms
    r = u - Y @ phi
    sigma2 = float(r @ r) / (n - k)
    inv_s = np.linalg.inv(Ys.T @ Ys)
    cov = sigma2 * inv_s / np.outer(norms, norms)
    cov = (cov + cov.T) / 2  # the inverse is symmetric only to rounding
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return Fit(
        phi=phi,
        standard_errors=se,
        covariance=cov,
        residuals=r,
        rms=float(np.sqrt(np.mean(r**2))),
        condition_number=raw,
        condition_number_scaled=scaled,
    )
