r"""The pole-placement objective of Sect. 3.1 (Eq. 18-19), shared by ``analyze`` and ``synthesize``.

.. math::

    J = w_R \max_k |R_k^{-1}| + w_I \sum_k |I_k| + \mathcal{P}

    \mathcal{P} = 10^9 \sum_k \langle R_k > 0\rangle (1 + R_k)
      + 10^6 \sum_{jk} \langle |P_{jk}| > \bar P\rangle (1 + |P_{jk}|/\bar P)
      + 10^6 \sum_{jk} \langle |D_{jk}| > \bar D\rangle (1 + |D_{jk}|/\bar D)

where :math:`\lambda_k = R_k + i I_k` are the closed-loop eigenvalues and
:math:`P, D` the controller Jacobians of Eq. 20.  The paper prints the limits
one-sided; they bound gain magnitudes, so absolute values are used.  Limits are
strict: a gain exactly at its limit is not penalised.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.config import FieldError, positive, within

Array = NDArray[Any]

STABILITY_WEIGHT = 1e9
GAIN_WEIGHT = 1e6
#: the range of a gain limit, Nm/rad and Nm s/rad.  Above it a one-milliradian sensor step (or 0.1 rad/s)
#: asks for 100 Nm, past any orthosis motor; 1e308 overflowed the bounds of the design's parametrisation
#: (make fuzz: LinAlgError from infs).  The floor only keeps |P| / limit finite: a tiny limit is a legal
#: way to ask for a search that finds nothing
P_LIMIT_RANGE_NM_PER_RAD = (1e-9, 1e5)
D_LIMIT_RANGE_NM_S_PER_RAD = (1e-9, 1e3)
#: |R| below this counts as on the imaginary axis (keeps J finite)
_MIN_ABS_REAL = 1e-12


@dataclass(frozen=True)
class ObjectiveConfig:
    """Weights and limits of Eq. 18-19 (paper: 10, 1, 100 Nm/rad, 10 Nm s/rad)."""

    w_real: float = 10.0
    w_imag: float = 1.0
    p_limit_nm_per_rad: float = 100.0
    d_limit_nm_s_per_rad: float = 10.0

    def __post_init__(self) -> None:
        positive(self.w_real, "w_real")
        if not (self.w_imag >= 0):
            raise FieldError("w_imag", f"must be >= 0, got {self.w_imag!r}")
        check_gain_limits(
            self.p_limit_nm_per_rad, self.d_limit_nm_s_per_rad, "p_limit_nm_per_rad", "d_limit_nm_s_per_rad"
        )


#: the range of a gain search's box: a gain of 1e4 (Nm/rad or Nm s/rad, or a dimensionless MBC weight)
#: is past every limit above; 1e308 overflowed the search's sampling (make fuzz: OverflowError)
GAIN_BOUND_MAX = 1e4


def check_gain_bounds(lo: float, hi: float, key: str) -> None:
    """Refuse a search box ``[lo, hi]`` reaching beyond ``GAIN_BOUND_MAX`` in magnitude.

    Parameters
    ----------
    lo, hi : float
        The box's bounds.
    key : str
        Its key in the config, for the error.
    """
    within(lo, key, -GAIN_BOUND_MAX, GAIN_BOUND_MAX, "")
    within(hi, key, -GAIN_BOUND_MAX, GAIN_BOUND_MAX, "")


def check_gain_limits(p_limit: float, d_limit: float, p_key: str, d_key: str) -> None:
    """Refuse gain limits outside their physical range (``P_LIMIT_RANGE_NM_PER_RAD``, ``D_LIMIT_...``).

    Parameters
    ----------
    p_limit, d_limit : float
        The limits on |P| (Nm/rad) and |D| (Nm s/rad).
    p_key, d_key : str
        Their keys in the config, for the error.
    """
    within(p_limit, p_key, *P_LIMIT_RANGE_NM_PER_RAD, "Nm/rad")
    within(d_limit, d_key, *D_LIMIT_RANGE_NM_S_PER_RAD, "Nm s/rad")


@dataclass(frozen=True)
class ObjectiveTerms:
    """J of Eq. 18 and its parts: the real and imaginary eigenvalue terms and the three penalties."""

    J: float
    real_term: float
    imag_term: float
    stability_penalty: float
    p_penalty: float
    d_penalty: float

    @property
    def penalty(self) -> float:
        r""":math:`\mathcal{P}`: the stability penalty plus the P and D limit penalties."""
        return self.stability_penalty + self.p_penalty + self.d_penalty

    @property
    def feasible(self) -> bool:
        """No penalty: no eigenvalue with a positive real part and every gain within its limit."""
        return self.penalty == 0.0

    def as_dict(self) -> dict[str, float]:
        """The terms by name, ``penalty`` included."""
        return {
            "J": self.J,
            "real_term": self.real_term,
            "imag_term": self.imag_term,
            "penalty": self.penalty,
            "stability_penalty": self.stability_penalty,
            "p_penalty": self.p_penalty,
            "d_penalty": self.d_penalty,
        }


def _limit_penalty(values: ArrayLike, limit: float) -> float:
    # plain floats: a 2x3 matrix is cheaper to walk in Python than through several numpy calls
    total = 0.0
    for v in np.asarray(values, dtype=float).ravel().tolist():
        a = abs(v)
        if a > limit:
            total += 1.0 + a / limit
    return GAIN_WEIGHT * total


def gain_penalties(P: ArrayLike, D: ArrayLike, cfg: ObjectiveConfig) -> tuple[float, float]:
    r"""The gain-limit penalties of Eq. 19 on P and on D: :math:`10^6 (1 + |x|/\bar x)` per entry beyond its limit.

    Parameters
    ----------
    P : array_like
        Controller Jacobian :math:`\partial K/\partial q`, Nm/rad (2x3).
    D : array_like
        Controller Jacobian :math:`\partial K/\partial\dot q`, Nm s/rad (2x3).
    cfg : ObjectiveConfig
        Supplies the limits :math:`\bar P` and :math:`\bar D`.
    """
    return _limit_penalty(P, cfg.p_limit_nm_per_rad), _limit_penalty(D, cfg.d_limit_nm_s_per_rad)


def objective_terms(eigenvalues: ArrayLike, P: ArrayLike, D: ArrayLike, cfg: ObjectiveConfig) -> ObjectiveTerms:
    r"""The terms of J for closed-loop eigenvalues and controller Jacobians P, D (Eq. 18-19).

    Parameters
    ----------
    eigenvalues : array_like
        Closed-loop eigenvalues :math:`\lambda_k = R_k + i I_k`, 1/s, any shape.
    P : array_like
        Controller Jacobian :math:`\partial K/\partial q`, Nm/rad (2x3).
    D : array_like
        Controller Jacobian :math:`\partial K/\partial\dot q`, Nm s/rad (2x3).
    cfg : ObjectiveConfig
        The weights :math:`w_R, w_I` and the gain limits.
    """
    lam = np.asarray(eigenvalues, dtype=complex).ravel()
    R = lam.real.tolist()
    I = lam.imag.tolist()  # noqa: E741 - the paper's symbol
    # max_k |1/R_k| = 1 / min_k |R_k|
    real_term = cfg.w_real / max(min(abs(r) for r in R), _MIN_ABS_REAL)
    imag_term = cfg.w_imag * sum(abs(i) for i in I)
    stab = STABILITY_WEIGHT * sum(1.0 + r for r in R if r > 0)
    pp, pd = gain_penalties(P, D, cfg)
    J = real_term + imag_term + stab + pp + pd
    return ObjectiveTerms(J, real_term, imag_term, stab, pp, pd)


def objective(A: ArrayLike, P: ArrayLike, D: ArrayLike, cfg: ObjectiveConfig) -> ObjectiveTerms:
    r"""J for a closed-loop state matrix A and controller Jacobians P, D.

    Parameters
    ----------
    A : array_like
        Closed-loop state matrix, 6x6, whose eigenvalues enter J.
    P : array_like
        Controller Jacobian :math:`\partial K/\partial q`, Nm/rad (2x3).
    D : array_like
        Controller Jacobian :math:`\partial K/\partial\dot q`, Nm s/rad (2x3).
    cfg : ObjectiveConfig
        The weights :math:`w_R, w_I` and the gain limits.
    """
    return objective_terms(np.linalg.eigvals(np.asarray(A, dtype=float)), P, D, cfg)
