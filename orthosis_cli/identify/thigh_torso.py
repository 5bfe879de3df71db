r"""Thigh-torso identification (Sect. 2.5): linear regression of Eq. 10.

The upside-down double pendulum (shank grounded) with :math:`q_1` the thigh angle
from the horizontal and :math:`q_2` the hip angle:

.. math::

    \begin{bmatrix}u_2\\u_3\end{bmatrix} =
    \begin{bmatrix} g c_1 & \dot\omega_1 & Y_{tt13} & \dot\omega_2\\
                    0 & 0 & Y_{tt23} & \dot\omega_2\end{bmatrix}\Phi_{ttn}
    + \begin{bmatrix}\dot q_1 & 0 & \mathrm{sgn}\,\dot q_1 & 0 & 1 & 0\\
                     0 & \dot q_2 & 0 & \mathrm{sgn}\,\dot q_2 & 0 & 1\end{bmatrix}\Phi_{tta}

with :math:`\dot\omega_1 = \ddot q_1`, :math:`\dot\omega_2 = \ddot q_1 + \ddot q_2`,
:math:`Y_{tt23} = c_2(L_2\ddot q_1 + g c_1) + s_2(L_2\dot q_1^2 - g s_1)`,
:math:`Y_{tt13} = Y_{tt23} - L_2 s_2(\dot q_1 + \dot q_2)^2 + L_2 c_2(\ddot q_1 + \ddot q_2)`
and sgn approximated as :math:`2S_{0.05} - 1`.  Velocities and accelerations come
from csaps-style smoothing splines of the measured angles (paper: p = 0.99).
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
from orthosis_cli.identify.data import ThighTorsoData
from orthosis_cli.identify.lab_csv import CsvColumns, CsvUnits, check_delimiter
from orthosis_cli.identify.params import ThighTorsoParams
from orthosis_cli.identify.regression import Fit, least_squares, physical
from orthosis_cli.identify.splines import SmoothingSpline
from orthosis_cli.model.ankle import smooth_sign
from orthosis_cli.model.params import GRAVITY_RANGE_M_PER_S2, LENGTH_RANGE_M

Array = NDArray[Any]

NAMES = [
    "thigh_mass_moment_kg_m",
    "thigh_inertia_kg_m2",
    "trunk_mass_moment_kg_m",
    "trunk_inertia_kg_m2",
    "knee_viscous_nm_s_per_rad",
    "hip_viscous_nm_s_per_rad",
    "knee_coulomb_nm",
    "hip_coulomb_nm",
    "knee_bias_nm",
    "hip_bias_nm",
]


@dataclass(frozen=True)
class ThighTorsoIdentConfig:
    """``identify-thigh-torso`` settings."""

    #: MATLAB csaps smoothing parameter (paper: 0.99)
    smoothing_p: float = 0.99
    #: L_2 (Table 1), the thigh length
    thigh_length_m: float = 0.301
    gravity_m_per_s2: float = 9.81
    #: sgn(v) ~ 2 S_w(v) - 1 with this w (paper: 0.05)
    sign_smoothing_rad_per_s: float = 0.05
    #: samples dropped at each end, where the natural spline's end conditions bias the derivatives
    edge_trim_s: float = 0.5
    max_angle_span_rad: float = math.pi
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
        # the model's link range: a length of 1e308 overflows the regressor (make fuzz: SVD did not converge)
        within(self.thigh_length_m, "thigh_length_m", *LENGTH_RANGE_M, "m")
        # the model's range: 1e308 overflows the regressor's gravity columns (make fuzz)
        within(self.gravity_m_per_s2, "gravity_m_per_s2", *GRAVITY_RANGE_M_PER_S2, "m/s^2")
        positive(self.sign_smoothing_rad_per_s, "sign_smoothing_rad_per_s")
        non_negative(self.edge_trim_s, "edge_trim_s")
        positive(self.max_angle_span_rad, "max_angle_span_rad")
        require(self.min_samples >= 11, "min_samples", "at least 11 (ten parameters and a residual)")
        positive(self.max_condition, "max_condition")
        check_delimiter(self.delimiter)


@dataclass(frozen=True)
class ThighTorsoResult:
    """The Eq. 10 fit (Table 5) and the smoothed signals, as :func:`identify` returns them.

    The signals are the samples kept after trimming ``edge_trim_s`` at each end; angles are
    [thigh, hip], torques [knee, hip].

    Attributes
    ----------
    params : ThighTorsoParams
        The estimates with their standard errors and the RMS errors at knee and hip.
    fit : Fit
        The least-squares fit, knee and hip equations interleaved.
    t : ndarray
        Sample times, s, shape (N,).
    q, qd, qdd : ndarray
        The smoothed angles (rad), velocities (rad/s) and accelerations (rad/s^2), shape (N, 2).
    u : ndarray
        The measured torques, Nm, shape (N, 2).
    u_fit : ndarray
        The identified model's torques, Nm, shape (N, 2).
    condition_number, condition_number_scaled : float
        Condition numbers of the regressor as it stands and with unit-norm columns.
    """

    params: ThighTorsoParams
    fit: Fit
    t: Array
    q: Array
    qd: Array
    qdd: Array
    u: Array
    u_fit: Array
    condition_number: float
    condition_number_scaled: float


def regressor(q: Array, qd: Array, qdd: Array, L2: float, g: float, sign_width: float) -> Array:
    """Eq. 10's [Y_ttn, Y_tta], shape (N, 2, 10).

    Parameters
    ----------
    q, qd, qdd : ndarray
        Thigh (from the horizontal) and hip angles (rad), velocities (rad/s) and accelerations
        (rad/s^2), shape (N, 2).
    L2 : float
        The thigh length L_2, m.
    g : float
        Gravitational acceleration, m/s^2.
    sign_width : float
        The width w of the sgn approximation :math:`2S_w - 1`, rad/s.
    """
    q1, q2 = q[:, 0], q[:, 1]
    d1, d2 = qd[:, 0], qd[:, 1]
    a1, a2 = qdd[:, 0], qdd[:, 1]
    c1, s1 = np.cos(q1), np.sin(q1)
    c2, s2 = np.cos(q2), np.sin(q2)
    Y23 = c2 * (L2 * a1 + g * c1) + s2 * (L2 * d1**2 - g * s1)
    Y13 = Y23 - L2 * s2 * (d1 + d2) ** 2 + L2 * c2 * (a1 + a2)
    wd2 = a1 + a2
    z = np.zeros_like(q1)
    one = np.ones_like(q1)
    sg1 = smooth_sign(d1, sign_width)
    sg2 = smooth_sign(d2, sign_width)
    row1 = np.stack([g * c1, a1, Y13, wd2, d1, z, sg1, z, one, z], axis=-1)
    row2 = np.stack([z, z, Y23, wd2, z, d2, z, sg2, z, one], axis=-1)
    return np.stack([row1, row2], axis=1)


def identify(data: ThighTorsoData, cfg: ThighTorsoIdentConfig = ThighTorsoIdentConfig()) -> ThighTorsoResult:
    """Splines, Eq. 10 regressor, least squares; see the module docstring.

    Parameters
    ----------
    data : ThighTorsoData
        The excitation record.
    cfg : ThighTorsoIdentConfig
        The smoothing, trimming, geometry and conditioning settings.

    Raises
    ------
    DataError
        If too few samples remain after trimming, the regressor is too ill-conditioned, or an estimate
        is not physical.
    """
    t = data.t
    keep = (t >= t[0] + cfg.edge_trim_s) & (t <= t[-1] - cfg.edge_trim_s)
    if int(keep.sum()) < cfg.min_samples:
        raise DataError(
            f"{data.source}: {int(keep.sum())} samples left after trimming edge_trim_s = {cfg.edge_trim_s} s at "
            f"each end; at least {cfg.min_samples} are needed"
        )
    q = np.empty((t.size, 2))
    qd = np.empty((t.size, 2))
    qdd = np.empty((t.size, 2))
    for j in range(2):
        sp = SmoothingSpline(t, data.q[:, j], cfg.smoothing_p)
        q[:, j], qd[:, j], qdd[:, j] = sp.derivatives(t)
    tk, qk, qdk, qddk, uk = t[keep], q[keep], qd[keep], qdd[keep], data.u[keep]
    Y = regressor(qk, qdk, qddk, cfg.thigh_length_m, cfg.gravity_m_per_s2, cfg.sign_smoothing_rad_per_s)
    fit = least_squares(
        Y.reshape(-1, len(NAMES)), uk.reshape(-1), names=NAMES, source=data.source, max_condition=cfg.max_condition
    )
    res = fit.residuals.reshape(-1, 2)
    rms = np.sqrt(np.mean(res**2, axis=0))
    params = physical(
        lambda: ThighTorsoParams(
            **{n: float(v) for n, v in zip(NAMES, fit.phi, strict=True)},
            standard_errors=[float(v) for v in fit.standard_errors],
            rms_nm=[float(v) for v in rms],
            description=f"identified by orthosis identify-thigh-torso from {data.source}",
        ),
        data.source,
    )
    return ThighTorsoResult(
        params=params,
        fit=fit,
        t=tk,
        q=qk,
        qd=qdk,
        qdd=qddk,
        u=uk,
        u_fit=uk - res,
        condition_number=fit.condition_number,
        condition_number_scaled=fit.condition_number_scaled,
    )


def write(path: Any, res: ThighTorsoResult, prov: Any, overwrite: bool, smoothing_p: float) -> None:
    """The ``orthosis/thigh-torso-params`` artefact: /params_yaml plus the fit's diagnostics and signals.

    Parameters
    ----------
    path : str or Path
        The output file.
    res : ThighTorsoResult
        The result of :func:`identify`.
    prov : Provenance
        Its provenance header.
    overwrite : bool
        Replace an existing file.
    smoothing_p : float
        The csaps smoothing parameter used, recorded as an attribute.
    """
    with artefacts.write_h5(path, prov, overwrite) as fh:
        fh["params_yaml"] = dump_yaml(res.params)
        fh.attrs["rms_nm"] = np.asarray(res.params.rms_nm)
        fh.attrs["condition_number"] = res.condition_number
        fh.attrs["condition_number_scaled"] = res.condition_number_scaled
        fh.attrs["smoothing_p"] = smoothing_p
        fh.attrs["parameter_names"] = ",".join(NAMES)
        fh["covariance"] = res.fit.covariance
        comp: dict[str, Any] = {"compression": "gzip", "shuffle": True}
        fh.create_dataset("fit/t_s", data=res.t, **comp)
        fh.create_dataset("fit/q_rad", data=res.q, **comp)
        fh.create_dataset("fit/qd_rad_per_s", data=res.qd, **comp)
        fh.create_dataset("fit/qdd_rad_per_s2", data=res.qdd, **comp)
        fh.create_dataset("fit/u_measured_nm", data=res.u, **comp)
        fh.create_dataset("fit/u_model_nm", data=res.u_fit, **comp)


def summary(res: ThighTorsoResult) -> dict[str, Any]:
    """The fit's headline numbers for the command's summary: estimates, standard errors, RMS, conditioning.

    Parameters
    ----------
    res : ThighTorsoResult
        The result of :func:`identify`.
    """
    p = res.params
    return {
        "params": {n: getattr(p, n) for n in NAMES},
        "standard_errors": dict(zip(NAMES, p.standard_errors or [], strict=True)),
        "rms_nm": {"knee": (p.rms_nm or [0, 0])[0], "hip": (p.rms_nm or [0, 0])[1]},
        "condition_number": res.condition_number,
        "condition_number_scaled": res.condition_number_scaled,
        "samples": int(res.t.size),
    }
