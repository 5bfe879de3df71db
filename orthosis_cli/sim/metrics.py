"""Trajectory metrics shared by ``simulate``, ``viability`` and ``run-rig`` (Sect. 4.1, 4.2).

All functions take time-major arrays with any leading batch shape:
``t`` (T,), ``q`` (..., T, 3), ``u`` (..., T, 2) actuator torques, ``zmp`` (..., T).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.config import positive

Array = NDArray[Any]

Q0 = np.array([math.pi / 2, 0.0, 0.0])


@dataclass(frozen=True)
class MetricThresholds:
    """Pass/fail thresholds (paper: 2 deg settling band, 2 deg hyperextension, 95 deg destabilised)."""

    settle_band_deg: float = 2.0
    hyperextension_deg: float = 2.0
    destabilised_deg: float = 95.0

    def __post_init__(self) -> None:
        positive(self.settle_band_deg, "settle_band_deg")
        positive(self.hyperextension_deg, "hyperextension_deg")
        positive(self.destabilised_deg, "destabilised_deg")


@dataclass(frozen=True)
class Metrics:
    """Metrics of one trajectory: settling time, peak torques, ZMP range and time outside, and the failures.

    ``hyperextended``, ``zmp_exit`` and ``destabilised`` are the three failures of Sect. 4.2, judged
    against :class:`MetricThresholds` and the support region.
    """

    settling_time_s: float  # NaN when it never settles
    peak_torque_knee_nm: float
    peak_torque_hip_nm: float
    peak_torque_nm: float  # Eq. 26
    zmp_min_m: float
    zmp_max_m: float
    zmp_time_outside_s: float
    peak_knee_hyperextension_deg: float
    hyperextended: bool
    zmp_exit: bool
    destabilised: bool
    #: the largest joint's distance from upright at the last sample (the steady-state error), deg
    final_error_deg: float = math.nan

    def as_dict(self) -> dict[str, Any]:
        """The metrics by name, NaN (never settled) as None so that the result is valid JSON."""
        d = asdict(self)
        return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in d.items()}


def settling_time(t: ArrayLike, q: ArrayLike, band_deg: float = 2.0) -> Array:
    """First time after which every joint stays within ``band_deg`` of upright (NaN if never).

    A trajectory that never leaves the band settles at ``t[0]``; one still outside at its last
    sample has not settled.

    Parameters
    ----------
    t : array_like
        Sample times, s, shape (T,).
    q : array_like
        Joint angles, rad, shape (..., T, 3).
    band_deg : float
        Half-width of the settling band about upright, deg, applied to each joint.
    """
    ta = np.asarray(t, dtype=float)
    dev = np.abs(np.asarray(q, dtype=float) - Q0).max(axis=-1)  # (..., T)
    outside = dev > math.radians(band_deg)
    # index of the last sample outside the band; settled from the next sample on
    T = outside.shape[-1]
    rev = outside[..., ::-1]
    any_out = outside.any(axis=-1)
    last_out = T - 1 - np.argmax(rev, axis=-1)
    idx = np.where(any_out, last_out + 1, 0)
    res = np.where(idx < T, ta[np.minimum(idx, T - 1)], np.nan)
    return np.asarray(res)


def time_outside(t: ArrayLike, inside: ArrayLike) -> Array:
    """Total time with ``inside`` False, each sample weighted by its share of the time grid.

    The weights are :func:`numpy.gradient` of ``t`` (half the intervals either side of a sample).

    Parameters
    ----------
    t : array_like
        Sample times, s, shape (T,).
    inside : array_like
        Whether each sample is inside (e.g. the ZMP in the support region), bool, shape (..., T).
    """
    ta = np.asarray(t, dtype=float)
    w = np.gradient(ta) if ta.size > 1 else np.zeros_like(ta)
    return np.asarray(np.sum(np.where(np.asarray(inside), 0.0, w), axis=-1))


def compute(
    t: ArrayLike,
    q: ArrayLike,
    u: ArrayLike,
    zmp: ArrayLike,
    support: tuple[float, float],
    thresholds: MetricThresholds = MetricThresholds(),
) -> dict[str, Array]:
    """Batched metrics as arrays of the batch shape.

    Keys as the fields of :class:`Metrics`.  Hyperextension is a positive knee angle q2; a run is
    destabilised when any joint goes beyond ``destabilised_deg`` of upright.

    Parameters
    ----------
    t : array_like
        Sample times, s, shape (T,).
    q : array_like
        Joint angles, rad, shape (..., T, 3).
    u : array_like
        Actuator torques [u2, u3] (knee, hip), Nm, shape (..., T, 2).
    zmp : array_like
        ZMP, m from the ankle, anterior-positive, shape (..., T).
    support : (float, float)
        Heel and toe ends of the support region, m, in the ZMP's coordinate.
    thresholds : MetricThresholds
        The settling band and the hyperextension and destabilisation thresholds.
    """
    qa = np.asarray(q, dtype=float)
    ua = np.abs(np.asarray(u, dtype=float))
    za = np.asarray(zmp, dtype=float)
    heel, toe = support
    inside = (za >= heel) & (za <= toe)
    peak_k = ua[..., 0].max(axis=-1)
    peak_h = ua[..., 1].max(axis=-1)
    hyper = np.maximum(np.degrees(qa[..., 1].max(axis=-1)), 0.0)
    dev = np.degrees(np.abs(qa - Q0)).max(axis=(-1, -2))
    # a run whose state overflowed has fallen, whatever the comparisons with NaN say
    diverged = ~np.isfinite(qa).all(axis=(-1, -2))
    settle = np.where(diverged, np.nan, settling_time(t, qa, thresholds.settle_band_deg))
    return {
        "settling_time_s": settle,
        "peak_torque_knee_nm": peak_k,
        "peak_torque_hip_nm": peak_h,
        "peak_torque_nm": np.maximum(peak_k, peak_h),
        "zmp_min_m": za.min(axis=-1),
        "zmp_max_m": za.max(axis=-1),
        "zmp_time_outside_s": time_outside(t, inside),
        "peak_knee_hyperextension_deg": hyper,
        "hyperextended": hyper >= thresholds.hyperextension_deg,
        "zmp_exit": ~inside.all(axis=-1),
        "destabilised": (dev > thresholds.destabilised_deg) | diverged,
        "final_error_deg": np.degrees(np.abs(qa[..., -1, :] - Q0)).max(axis=-1),
    }


def trajectory_metrics(
    t: ArrayLike,
    q: ArrayLike,
    u: ArrayLike,
    zmp: ArrayLike,
    support: tuple[float, float],
    thresholds: MetricThresholds = MetricThresholds(),
) -> Metrics:
    """Metrics of one trajectory (no batch axes).

    Parameters
    ----------
    t : array_like
        Sample times, s, shape (T,).
    q : array_like
        Joint angles, rad, shape (T, 3).
    u : array_like
        Actuator torques [u2, u3] (knee, hip), Nm, shape (T, 2).
    zmp : array_like
        ZMP, m from the ankle, anterior-positive, shape (T,).
    support : (float, float)
        Heel and toe ends of the support region, m.
    thresholds : MetricThresholds
        The settling band and the hyperextension and destabilisation thresholds.
    """
    d = compute(t, q, u, zmp, support, thresholds)
    vals: dict[str, Any] = {}
    for k, v in d.items():
        x = np.asarray(v).item()
        vals[k] = bool(x) if isinstance(x, (bool, np.bool_)) else float(x)
    return Metrics(**vals)
