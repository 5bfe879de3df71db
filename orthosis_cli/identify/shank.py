r"""Shank identification (Sect. 2.4): linear regression of Eq. 9 on release responses.

.. math::

    u_1 = [\,g c_1 \;\; \ddot q_1\,]\,\Phi_{sn}
        + [\,\langle q_1 < q_r\rangle \dot q_1 \;\; \langle q_1 > q_r\rangle \dot q_1\,]\,\Phi_{sa},
    \qquad \Phi_{sn} = [m_1x_1,\; I_1 + m_1x_1^2]^\top,\; \Phi_{sa} = [d_{ap},\; d_{ad}]^\top

The input is the foot's torque on the shank, :math:`u_1 = -M_a(\theta)`, from the
identified ankle model (Eq. 8).  The IMU measures the foot angle :math:`\theta`;
the shank angle is :math:`q_1 = \pi/2 + (\theta - \theta^*)` with :math:`\theta^*`
the zero-moment angle of the identified ankle.  Each trial is cut at the release,
a short window after it is dropped (the experimenter's hand at the cut), a
csaps-style smoothing spline (paper: p = 1 - 1e-8) is fitted to the rest and
differentiated twice.

The threshold :math:`q_r` (relative to upright) comes from the config, or from a
1-D search that minimises the regression residual: the residual is piecewise
constant in :math:`q_r` between measured angles, so it is evaluated on a grid of
candidates between two quantiles of the measured :math:`q_1`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli import artefacts
from orthosis_cli.config import dump_yaml, non_negative, positive, require, within
from orthosis_cli.errors import DataError
from orthosis_cli.identify.data import ShankData
from orthosis_cli.identify.lab_csv import CsvColumns, CsvUnits, check_delimiter
from orthosis_cli.identify.params import AnkleParams, ShankParams
from orthosis_cli.identify.regression import Fit, least_squares, physical
from orthosis_cli.identify.splines import SmoothingSpline
from orthosis_cli.model.ankle import moment as eq8
from orthosis_cli.model.ankle import zero_moment_angle
from orthosis_cli.model.params import GRAVITY_RANGE_M_PER_S2

Array = NDArray[Any]

NAMES = ["mass_moment_kg_m", "inertia_kg_m2", "plantar_damping_nm_s_per_rad", "dorsi_damping_nm_s_per_rad"]


@dataclass(frozen=True)
class ShankIdentConfig:
    """``identify-shank`` settings."""

    #: MATLAB csaps smoothing parameter (paper: 1 - 1e-8)
    smoothing_p: float = 1.0 - 1.0e-8
    gravity_m_per_s2: float = 9.81
    #: samples dropped right after each release (the cut disturbs the shank)
    trim_after_release_s: float = 0.04
    #: samples dropped at both ends of each fitted segment (the spline's natural end conditions)
    edge_trim_s: float = 0.01
    #: hold m1 x1 at this value (kg m, e.g. weighed and balanced separately) instead of estimating it;
    #: null = estimate it from the releases as Eq. 9 does (poorly determined: see docs/identification.md);
    #: an estimate <= 0 is then refused (exit 7) with this key named
    mass_moment_kg_m: float | None = None
    #: q_r - pi/2 in rad; null = search for the value that minimises the residual
    damping_threshold_rad: float | None = None
    #: the search spans the measured q1 between these quantiles
    search_quantiles: tuple[float, float] = (0.1, 0.9)
    search_points: int = 201
    max_angle_span_rad: float = 1.0
    #: samples per trial needed after trimming, for the spline
    min_samples: int = 50
    #: refuse a regressor (unit-norm columns) worse conditioned than this
    max_condition: float = 1.0e4
    #: a lab's CSV: the column of each quantity, its unit, the delimiter (docs/identification.md)
    columns: CsvColumns = CsvColumns()
    units: CsvUnits = CsvUnits()
    delimiter: str = "auto"

    def __post_init__(self) -> None:
        # MATLAB csaps semantics; below 1e-12 the spline's weight (1 - p) / p overflows (5e-324: exit 70)
        require(1e-12 <= self.smoothing_p <= 1.0, "smoothing_p", "must lie in [1e-12, 1] (MATLAB csaps semantics)")
        within(self.gravity_m_per_s2, "gravity_m_per_s2", *GRAVITY_RANGE_M_PER_S2, "m/s^2")
        non_negative(self.trim_after_release_s, "trim_after_release_s")
        non_negative(self.edge_trim_s, "edge_trim_s")
        lo, hi = self.search_quantiles
        require(0.0 <= lo < hi <= 1.0, "search_quantiles", f"expected 0 <= low < high <= 1, got {[lo, hi]}")
        # each point is one least-squares fit; past 10001 the grid is finer than the angle sensor's resolution
        # (2 pi / 2**14 = 3.8e-4 rad over a search range of about 1 rad) and only costs time
        require(3 <= self.search_points <= 10001, "search_points", f"must be in 3..10001, got {self.search_points}")
        positive(self.max_angle_span_rad, "max_angle_span_rad")
        require(self.min_samples >= 5, "min_samples", "at least 5")
        positive(self.max_condition, "max_condition")
        check_delimiter(self.delimiter)
        if self.mass_moment_kg_m is not None:
            require(math.isfinite(self.mass_moment_kg_m), "mass_moment_kg_m", "must be a finite number or null")


@dataclass(frozen=True)
class ShankResult:
    """The Eq. 9 fit (Table 4), the q_r search and the smoothed signals, as :func:`identify` returns them.

    The signal arrays hold every kept sample of every trial, concatenated, shape (N,).

    Attributes
    ----------
    params : ShankParams
        The estimates with their standard errors, RMS error and the chosen threshold.
    fit : Fit
        The least-squares fit at the chosen threshold (without the m1 x1 column when it is held).
    threshold_rad : float
        The chosen :math:`q_r - \\pi/2`, rad.
    search_thresholds, search_rms : ndarray
        The candidate thresholds (rad) and the RMS error at each (Nm; inf where the fit failed).
    t : ndarray
        Sample times, s.
    trial : ndarray
        Index of the trial each sample belongs to, in the order of ``ShankData.trials``.
    q1, qd1, qdd1 : ndarray
        The smoothed shank angle (rad), velocity (rad/s) and acceleration (rad/s^2).
    u1 : ndarray
        The foot's torque on the shank, :math:`-M_a(\\theta)`, Nm.
    u1_fit : ndarray
        The identified model's u_1, Nm.
    theta_star : float
        The zero-moment angle of the ankle model, rad.
    held_mass_moment : bool
        Whether m1 x1 was held at the configured value rather than estimated.
    """

    params: ShankParams
    fit: Fit
    threshold_rad: float
    search_thresholds: Array
    search_rms: Array
    t: Array
    trial: Array
    q1: Array
    qd1: Array
    qdd1: Array
    u1: Array
    u1_fit: Array
    theta_star: float
    held_mass_moment: bool


def _prepare(data: ShankData, ankle: AnkleParams, cfg: ShankIdentConfig) -> dict[str, Array]:
    theta_star = zero_moment_angle(ankle)
    cols: dict[str, list[Array]] = {k: [] for k in ("t", "trial", "q1", "qd1", "qdd1", "u1")}
    for k, tr in enumerate(data.trials):
        seg = tr.t >= tr.release_time + cfg.trim_after_release_s
        n = int(seg.sum())
        if n < cfg.min_samples:
            raise DataError(
                f"{data.source}: trial {tr.name} has {n} samples after the release and trim_after_release_s = "
                f"{cfg.trim_after_release_s} s; at least {cfg.min_samples} are needed for the smoothing spline"
            )
        t = tr.t[seg]
        sp = SmoothingSpline(t, tr.angle[seg], cfg.smoothing_p)
        th, thd, thdd = sp.derivatives(t)
        # the natural spline's end conditions (f'' = 0) bias both ends of each segment
        keep = (t >= t[0] + cfg.edge_trim_s) & (t <= t[-1] - cfg.edge_trim_s)
        if int(keep.sum()) < cfg.min_samples:
            raise DataError(
                f"{data.source}: trial {tr.name} has {int(keep.sum())} samples left after trimming edge_trim_s = "
                f"{cfg.edge_trim_s} s at each end; at least {cfg.min_samples} are needed"
            )
        cols["t"].append(t[keep])
        cols["trial"].append(np.full(int(keep.sum()), k))
        cols["q1"].append(math.pi / 2 + th[keep] - theta_star)
        cols["qd1"].append(thd[keep])
        cols["qdd1"].append(thdd[keep])
        # the foot's torque on the shank is restoring: u1 = -M_a(theta)
        cols["u1"].append(-eq8(ankle, th[keep]))
    if not cols["t"]:
        raise DataError(f"{data.source}: no release trial to regress on (the data hold no samples)")
    out = {k: np.concatenate(v) for k, v in cols.items()}
    out["theta_star"] = np.array(theta_star)
    return out


def regressor(q1: Array, qd1: Array, qdd1: Array, threshold_rad: float, g: float) -> Array:
    """Eq. 9's [Y_sn, Y_sa] with q_r = pi/2 + threshold_rad, shape (N, 4).

    Parameters
    ----------
    q1, qd1, qdd1 : ndarray
        Shank angle (rad), velocity (rad/s) and acceleration (rad/s^2), shape (N,).
    threshold_rad : float
        :math:`q_r - \\pi/2`, rad: d_ap acts below q_r, d_ad at and above it.
    g : float
        Gravitational acceleration, m/s^2.
    """
    below = q1 < math.pi / 2 + threshold_rad
    return np.stack([g * np.cos(q1), qdd1, below * qd1, ~below * qd1], axis=-1)


def identify(data: ShankData, ankle: AnkleParams, cfg: ShankIdentConfig = ShankIdentConfig()) -> ShankResult:
    """Splines, Eq. 9 regressor with the ankle moment as input, q_r search, least squares.

    Parameters
    ----------
    data : ShankData
        The release trials.
    ankle : AnkleParams
        The identified foot (Eq. 8): it gives the input u_1 and the zero-moment angle.
    cfg : ShankIdentConfig
        The smoothing, trimming, threshold and conditioning settings.

    Raises
    ------
    DataError
        If a trial is too short after trimming, the regressor is too ill-conditioned at every threshold,
        or an estimate is not physical.
    """
    d = _prepare(data, ankle, cfg)
    q1, qd1, qdd1, u1 = d["q1"], d["qd1"], d["qdd1"], d["u1"]
    g = cfg.gravity_m_per_s2
    held = cfg.mass_moment_kg_m
    # with m1 x1 held, its known gravity torque moves to the left-hand side and its column is dropped
    cols = slice(1, 4) if held is not None else slice(0, 4)
    lhs = u1 - g * np.cos(q1) * held if held is not None else u1

    def solve(thr: float) -> Fit:
        return least_squares(
            regressor(q1, qd1, qdd1, thr, g)[:, cols],
            lhs,
            names=NAMES[cols],
            source=data.source,
            max_condition=cfg.max_condition,
        )

    if cfg.damping_threshold_rad is not None:
        thr = cfg.damping_threshold_rad
        grid = np.array([thr])
        rms = np.array([solve(thr).rms])
    else:
        lo, hi = np.quantile(q1 - math.pi / 2, cfg.search_quantiles)
        grid = np.linspace(lo, hi, cfg.search_points)
        rms = np.array([_rms_or_inf(solve, float(x)) for x in grid])
        if not np.isfinite(rms).any():
            solve(float(grid[0]))  # raises the conditioning error with its message
        thr = float(grid[int(np.argmin(rms))])
    fit = solve(thr)
    if held is None and not fit.phi[0] > 0:
        # the shank's centre of mass lies above the ankle: m1 x1 > 0.  Release data hardly determine
        # it (docs/identification.md), so a sign error here is the data's limit, not the device's
        raise DataError(
            f"{data.source}: m1 x1 estimated at {fit.phi[0]:.3g} kg m, unphysical (must be > 0); release data "
            "hardly determine it: hold a measured value with mass_moment_kg_m in the config "
            "(or --set mass_moment_kg_m=VALUE; the paper's Table 4 gives 0.00415)"
        )
    phi = fit.phi if held is None else np.concatenate([[held], fit.phi])
    se = fit.standard_errors if held is None else np.concatenate([[0.0], fit.standard_errors])
    params = physical(
        lambda: ShankParams(
            **{n: float(v) for n, v in zip(NAMES, phi, strict=True)},
            standard_errors=[float(v) for v in se],
            rms_nm=fit.rms,
            description=f"identified by orthosis identify-shank from {data.source}"
            + (f" (m1 x1 held at {held} kg m, not estimated)" if held is not None else ""),
            damping_threshold_rad=thr,
        ),
        data.source,
    )
    return ShankResult(
        params=params,
        fit=fit,
        threshold_rad=thr,
        search_thresholds=grid,
        search_rms=rms,
        t=d["t"],
        trial=d["trial"],
        q1=q1,
        qd1=qd1,
        qdd1=qdd1,
        u1=u1,
        u1_fit=u1 - fit.residuals,
        held_mass_moment=held is not None,
        theta_star=float(d["theta_star"]),
    )


def _rms_or_inf(solve: Any, thr: float) -> float:
    try:
        return float(solve(thr).rms)
    except DataError:
        return math.inf


def write(path: Any, res: ShankResult, prov: Any, overwrite: bool, smoothing_p: float) -> None:
    """The ``orthosis/shank-params`` artefact: /params_yaml plus the fit's diagnostics, the q_r search and signals.

    Parameters
    ----------
    path : str or Path
        The output file.
    res : ShankResult
        The result of :func:`identify`.
    prov : Provenance
        Its provenance header.
    overwrite : bool
        Replace an existing file.
    smoothing_p : float
        The csaps smoothing parameter used, recorded as an attribute.
    """
    comp: dict[str, Any] = {"compression": "gzip", "shuffle": True}
    with artefacts.write_h5(path, prov, overwrite) as fh:
        fh["params_yaml"] = dump_yaml(res.params)
        fh.attrs["rms_nm"] = res.fit.rms
        fh.attrs["condition_number"] = res.fit.condition_number
        fh.attrs["condition_number_scaled"] = res.fit.condition_number_scaled
        fh.attrs["smoothing_p"] = smoothing_p
        fh.attrs["damping_threshold_rad"] = res.threshold_rad
        fh.attrs["theta_star_rad"] = res.theta_star
        fh.attrs["mass_moment_held"] = res.held_mass_moment
        fh.attrs["parameter_names"] = ",".join(NAMES)
        fh["covariance"] = res.fit.covariance
        fh["q_r_search/threshold_rad"] = res.search_thresholds
        fh["q_r_search/rms_nm"] = res.search_rms
        for name, arr in (
            ("t_s", res.t),
            ("trial", res.trial),
            ("q1_rad", res.q1),
            ("qd1_rad_per_s", res.qd1),
            ("qdd1_rad_per_s2", res.qdd1),
            ("u1_ankle_nm", res.u1),
            ("u1_model_nm", res.u1_fit),
        ):
            fh.create_dataset(f"fit/{name}", data=arr, **comp)


def summary(res: ShankResult) -> dict[str, Any]:
    """The fit's headline numbers for the command's summary: estimates, standard errors, q_r, RMS, conditioning.

    Parameters
    ----------
    res : ShankResult
        The result of :func:`identify`.
    """
    p = res.params
    return {
        "params": {n: getattr(p, n) for n in NAMES},
        "standard_errors": dict(zip(NAMES, p.standard_errors or [], strict=True)),
        "damping_threshold_rad": res.threshold_rad,
        "mass_moment_held": res.held_mass_moment,
        "rms_nm": p.rms_nm,
        "condition_number": res.fit.condition_number,
        "condition_number_scaled": res.fit.condition_number_scaled,
        "samples": int(res.t.size),
    }
