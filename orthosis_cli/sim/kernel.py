r"""The compiled (numba) copy of the closed loop of Fig. 8, for the batch engines.

A viability map is thousands of 5 s simulations.  The numpy path
(:class:`~orthosis_cli.sim.integrate.ClosedLoop`) costs about 8 ms per cell even
batched, dominated by array temporaries of size 3; the compiled loop runs a cell
in about 2 ms, keeps the metrics as running maxima instead of storing the
trajectory, and stops a cell once its outcome is decided.  The rig's standing
legs (:func:`step_held`) and ``simulate`` (:func:`run_trajectory`) step the same
code.

The closed loop travels as three float vectors, laid out by the named offsets
below: the plant (:func:`pack_plant`), the controller (:func:`pack_controller`)
and the engine's settings (:func:`settings`).  The plant and the controller are
separate because the controller's model need not be the plant's (a robustness
run perturbs the plant only).  Every term is the scalar form of a function of
:mod:`orthosis_cli.model` or :mod:`orthosis_cli.control.controllers`, with
``fastmath`` off.  The copy is pinned to the numpy path by
``tests/test_integrate.py`` (accelerations, torques and ZMP to about 1e-12
relative at random states, RK4 step for step), and its classifications to
tight-tolerance adaptive integration by ``tests/test_viability.py``.

Every function releases the GIL (``nogil``), so cells run on threads.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from orthosis_cli.control.controllers import Controller, LinearController, MomentumController, PassiveController
from orthosis_cli.errors import ConfigError
from orthosis_cli.model.model import Model
from orthosis_cli.model.plant import Plant

Array = NDArray[Any]

# -- the plant vector ------------------------------------------------------------------------
_P_PHI = 0  # 6: Phi_1..Phi_6
_P_L1, _P_L2, _P_G = 6, 7, 8
_P_ANKLE = 9  # 7: k_p, k_d, theta_p, theta_d, theta_0, beta, theta_star
_P_FR = 16  # 8: d_ap, d_ad, d_k, d_h, c_k, c_h, b_k, b_h
_P_QR, _P_QR_W, _P_SGN_W = 24, 25, 26
_P_FLAGS = 27  # 5: ankle_stiffness, ankle_damping, viscous, coulomb, bias
_F_STIFFNESS, _F_ANKLE_DAMPING, _F_VISCOUS, _F_COULOMB, _F_BIAS = range(_P_FLAGS, _P_FLAGS + 5)
_P_LIMIT = 32  # torque limit (inf when none)
_P_MASS, _P_H, _P_HEEL, _P_TOE = 33, 34, 35, 36
N_PLANT = 37

# -- the controller vector -------------------------------------------------------------------
#: controller codes
CTRL_PASSIVE, CTRL_MBC, CTRL_LINEAR = 0, 1, 2
_C_CODE = 0
_C_GAINS = 1  # 12: mbc gains (8) or P (6) and D (6), row-major, rows knee and hip
_C_PHI = 13  # 6: the controller's model, Phi_1..Phi_6 (the MBC's momentum and gravity terms)
_C_L1, _C_L2, _C_G = 19, 20, 21
N_CTRL = 22

# -- the engine's settings -------------------------------------------------------------------
_S_DT, _S_STEPS, _S_BAND, _S_DESTAB, _S_HYPER = 0, 1, 2, 3, 4
_S_EARLY, _S_REST_SPEED, _S_REST_MARGIN, _S_REST_TORQUE, _S_STOP_AT_FAILURE = 5, 6, 7, 8, 9
N_SETTINGS = 10

#: columns of :func:`run_cells`' result
CELL_FIELDS = (
    "peak_torque_knee_nm",
    "peak_torque_hip_nm",
    "max_knee_rad",
    "max_dev_rad",
    "zmp_min_m",
    "zmp_max_m",
    "n_outside_support",
    "last_outside_band",
    "n_samples",
    "stopped_step",
    "first_failure_step",
)
N_FIELDS = len(CELL_FIELDS)


def pack_plant(plant: Plant) -> Array:
    """The plant as the kernel's float vector (the same numbers the numpy path uses).

    Parameters
    ----------
    plant : Plant
        The model and the options of its non-nominal terms and actuator limit.
    """
    m = plant.model
    prm = m.params
    a = prm.assumptions
    ak = prm.ankle_stiffness
    fr = prm.friction
    o = plant.options
    p = np.zeros(N_PLANT)
    p[_P_PHI : _P_PHI + 6] = m.geometry.phi
    p[_P_L1], p[_P_L2], p[_P_G] = m.geometry.l1, m.geometry.l2, m.geometry.g
    p[_P_ANKLE : _P_ANKLE + 7] = (*ak.as_tuple(), m.ankle.theta_star)
    p[_P_FR : _P_FR + 8] = fr.as_tuple()
    p[_P_QR], p[_P_QR_W], p[_P_SGN_W] = (
        a.ankle_damping_threshold_rad,
        a.ankle_damping_switch_width_rad,
        a.sign_smoothing_rad_per_s,
    )
    p[_P_FLAGS : _P_FLAGS + 5] = (o.ankle_stiffness, o.ankle_damping, o.viscous, o.coulomb, o.bias)
    p[_P_LIMIT] = math.inf if o.torque_limit_nm is None else o.torque_limit_nm
    p[_P_MASS], p[_P_H], p[_P_HEEL], p[_P_TOE] = a.supported_mass, a.ankle_height_m, a.support_heel_m, a.support_toe_m
    return p


def pack_controller(controller: Controller) -> Array:
    """A controller as the kernel's float vector, with the model it computes its terms from.

    Parameters
    ----------
    controller : Controller
        A momentum-based, linear (LQR or linearised MBC) or passive controller.
    """
    c = np.zeros(N_CTRL)
    if isinstance(controller, MomentumController):
        c[_C_CODE] = CTRL_MBC
        c[_C_GAINS : _C_GAINS + 8] = controller.gains.as_array()
        _pack_controller_model(c, controller.model)
    elif isinstance(controller, LinearController):
        c[_C_CODE] = CTRL_LINEAR
        c[_C_GAINS : _C_GAINS + 6] = controller.P.ravel()
        c[_C_GAINS + 6 : _C_GAINS + 12] = controller.D.ravel()
    elif isinstance(controller, PassiveController):
        c[_C_CODE] = CTRL_PASSIVE
    else:
        raise ConfigError(f"controller {getattr(controller, 'name', controller)!r}: not supported by the batch engine")
    return c


def _pack_controller_model(c: Array, model: Model) -> None:
    c[_C_PHI : _C_PHI + 6] = model.geometry.phi
    c[_C_L1], c[_C_L2], c[_C_G] = model.geometry.l1, model.geometry.l2, model.geometry.g


def pack(plant: Plant, controller: Controller) -> tuple[Array, Array]:
    """The closed loop as the kernel's (plant, controller) vectors.

    Parameters
    ----------
    plant : Plant
        The plant.
    controller : Controller
        The controller.
    """
    return pack_plant(plant), pack_controller(controller)


def settings(
    dt: float,
    n_steps: int,
    band_rad: float,
    destab_rad: float,
    hyper_rad: float,
    *,
    early_stop: bool = False,
    rest_speed: float = 0.0,
    rest_margin_rad: float = 0.0,
    rest_torque_margin: float = 0.0,
    stop_at_failure: bool = False,
) -> Array:
    """The engine's settings vector for :func:`run_cells`.

    Parameters
    ----------
    dt : float
        RK4 step and sample interval (s).
    n_steps : int
        Steps to run (samples are taken at ``k dt``, ``k = 0..n_steps``).
    band_rad, destab_rad, hyper_rad : float
        Settling band, destabilisation threshold (any joint from upright) and the knee's
        hyperextension threshold (rad).
    early_stop : bool
        Stop a cell once it has destabilised or come to rest (see :func:`run_cells`).
    rest_speed, rest_margin_rad, rest_torque_margin : float
        What "at rest" means for ``early_stop`` (rad/s, rad, Nm).
    stop_at_failure : bool
        Stop a cell at its first failure (hyperextension, ZMP exit or destabilisation): its
        outcome is then a failure, though not which one if more would have followed.
    """
    s = np.zeros(N_SETTINGS)
    s[_S_DT], s[_S_STEPS], s[_S_BAND], s[_S_DESTAB], s[_S_HYPER] = dt, n_steps, band_rad, destab_rad, hyper_rad
    s[_S_EARLY], s[_S_REST_SPEED], s[_S_REST_MARGIN] = early_stop, rest_speed, rest_margin_rad
    s[_S_REST_TORQUE], s[_S_STOP_AT_FAILURE] = rest_torque_margin, stop_at_failure
    return s


@njit(cache=True, fastmath=False, inline="always", nogil=True)
def _tanh(z: float) -> float:  # pragma: no cover - compiled
    # one exp instead of tanh (measured 17% faster per cell; |error| ~1e-16, relative 1e-13 at |z| = 1e-3);
    # tanh rounds to exactly +-1 for |z| > 19.1, so the call is skipped there
    if z > 20.0:
        return 1.0
    if z < -20.0:
        return -1.0
    e = math.exp(-2.0 * abs(z))
    r = (1.0 - e) / (1.0 + e)
    return r if z >= 0.0 else -r


@njit(cache=True, fastmath=False, inline="always", nogil=True)
def _trig(q1: float, q2: float, q3: float) -> tuple[float, ...]:  # pragma: no cover - compiled
    # six transcendental calls; the sums of angles by the addition theorems (rounding ~1e-16)
    c1, s1 = math.cos(q1), math.sin(q1)
    c2, s2 = math.cos(q2), math.sin(q2)
    c3, s3 = math.cos(q3), math.sin(q3)
    c12 = c1 * c2 - s1 * s2
    s12 = s1 * c2 + c1 * s2
    c123 = c12 * c3 - s12 * s3
    s123 = s12 * c3 + c12 * s3
    c23 = c2 * c3 - s2 * s3
    s23 = s2 * c3 + c2 * s3
    return c1, s1, c2, s2, c3, s3, c12, s12, c123, s123, c23, s23


@njit(cache=True, fastmath=False, inline="always", nogil=True)
def _control(x: Array, tr: tuple[float, ...], c: Array) -> tuple[float, float]:  # pragma: no cover - compiled
    """[u2, u3] before saturation (controllers.py: MomentumController, LinearController, PassiveController)."""
    code = c[_C_CODE]
    k = c[_C_GAINS : _C_GAINS + 12]
    q1, q2, q3 = x[0], x[1], x[2]
    d1, d2, d3 = x[3], x[4], x[5]
    if code == CTRL_MBC:
        c1, s1, c2, _, c3, _, c12, s12, c123, s123, c23, _ = tr
        p1, p2, p3 = c[_C_PHI], c[_C_PHI + 1], c[_C_PHI + 2]
        p4, p5, p6 = c[_C_PHI + 3], c[_C_PHI + 4], c[_C_PHI + 5]
        l1, l2, g = c[_C_L1], c[_C_L2], c[_C_G]
        w1 = d1
        w2 = d1 + d2
        w3 = w2 + d3
        # momentum (pendulum.link_rows / momentum), Eq. 13-14
        r1 = p2 + l1 * p3 * c2 + l1 * p5 * c23
        r2 = p4 + l1 * p3 * c2 + l2 * p5 * c3
        r3 = p6 + l1 * p5 * c23 + l2 * p5 * c3
        L = r1 * w1 + r2 * w2 + r3 * w3
        Lp = -g * (p1 * c1 + p3 * c12 + p5 * c123)
        Lpp = g * (w1 * s1 * p1 + w2 * s12 * p3 + w3 * s123 * p5)
        # gravity compensation G2, G3 (pendulum.gravity)
        g2 = g * p3 * c12
        g3 = g * p5 * c123
        u2 = k[0] * L + k[1] * Lp + k[2] * Lpp
        u3 = k[3] * L + k[4] * Lp + k[5] * Lpp
        return u2 + k[6] * (q1 - math.pi / 2) + (g2 + g3), u3 + k[7] * q2 + g3
    if code == CTRL_LINEAR:
        e1 = q1 - math.pi / 2
        u2 = -(e1 * k[0] + q2 * k[1] + q3 * k[2]) - (d1 * k[6] + d2 * k[7] + d3 * k[8])
        u3 = -(e1 * k[3] + q2 * k[4] + q3 * k[5]) - (d1 * k[9] + d2 * k[10] + d3 * k[11])
        return u2, u3
    return 0.0, 0.0


@njit(cache=True, fastmath=False, inline="always", nogil=True)
def _accel(
    x: Array, tr: tuple[float, ...], p: Array, u2: float, u3: float
) -> tuple[float, float, float, float, float, float]:  # pragma: no cover - compiled
    """qdd of the plant (Plant.accel) for actuator torques [u2, u3]; also the saturated torques and u1."""
    c1, _, c2, s2, c3, s3, c12, _, c123, _, c23, s23 = tr
    p1, p2, p3 = p[_P_PHI], p[_P_PHI + 1], p[_P_PHI + 2]
    p4, p5, p6 = p[_P_PHI + 3], p[_P_PHI + 4], p[_P_PHI + 5]
    l1, l2, g = p[_P_L1], p[_P_L2], p[_P_G]
    q1 = x[0]
    d1, d2, d3 = x[3], x[4], x[5]
    w1 = d1
    w2 = d1 + d2
    w3 = w2 + d3
    lim = p[_P_LIMIT]
    u2 = min(max(u2, -lim), lim)
    u3 = min(max(u3, -lim), lim)
    # gravity (pendulum.gravity)
    g1 = g * p1 * c1
    g2 = g * p3 * c12
    g3 = g * p5 * c123
    G1 = g1 + g2 + g3
    G2 = g2 + g3
    G3 = g3
    # foot (ankle.Ankle.torque)
    u1 = 0.0
    if p[_F_STIFFNESS] != 0.0:
        kp, kd, thp, thd = p[_P_ANKLE], p[_P_ANKLE + 1], p[_P_ANKLE + 2], p[_P_ANKLE + 3]
        th0, beta, thstar = p[_P_ANKLE + 4], p[_P_ANKLE + 5], p[_P_ANKLE + 6]
        th = q1 - math.pi / 2 + thstar
        S = 0.5 * (1.0 + _tanh(0.5 * ((th - th0) / beta)))
        u1 = -((1.0 - S) * kp * (th - thp) + S * kd * (th - thd))
    # non-nominal terms (friction.torque)
    f1 = 0.0
    f2 = 0.0
    f3 = 0.0
    if p[_F_ANKLE_DAMPING] != 0.0:
        xs = q1 - (math.pi / 2 + p[_P_QR])
        s = 0.5 * (1.0 + _tanh(0.5 * (xs / p[_P_QR_W])))
        f1 = f1 + ((1.0 - s) * p[_P_FR] + s * p[_P_FR + 1]) * d1
    if p[_F_VISCOUS] != 0.0:
        f2 = f2 + p[_P_FR + 2] * d2
        f3 = f3 + p[_P_FR + 3] * d3
    if p[_F_COULOMB] != 0.0:
        f2 = f2 + p[_P_FR + 4] * _tanh(0.5 * d2 / p[_P_SGN_W])
        f3 = f3 + p[_P_FR + 5] * _tanh(0.5 * d3 / p[_P_SGN_W])
    if p[_F_BIAS] != 0.0:
        f2 = f2 + p[_P_FR + 6]
        f3 = f3 + p[_P_FR + 7]
    # Coriolis (pendulum.coriolis)
    a_ = l1 * p3
    b_ = l1 * p5
    c_ = l2 * p5
    h1 = -a_ * s2 * w2**2 - b_ * s23 * w3**2
    h2 = a_ * s2 * w1**2 - c_ * s3 * w3**2
    h3 = b_ * s23 * w1**2 + c_ * s3 * w2**2
    H1 = h1 + h2 + h3
    H2 = h2 + h3
    H3 = h3
    # mass matrix (pendulum.mass_matrix)
    m12 = a_ * c2
    m13 = b_ * c23
    m23 = c_ * c3
    M33 = p6
    M23 = m23 + p6
    M13 = m13 + m23 + p6
    M22 = p4 + 2.0 * m23 + p6
    M12 = m12 + m13 + p4 + 2.0 * m23 + p6
    M11 = p2 + p4 + p6 + 2.0 * (m12 + m13 + m23)
    b0 = u1 - f1 - H1 - G1
    b1 = u2 - f2 - H2 - G2
    b2 = u3 - f3 - H3 - G3
    # closed-form symmetric solve (pendulum.solve3)
    A = M22 * M33 - M23 * M23
    B = M13 * M23 - M12 * M33
    C = M12 * M23 - M13 * M22
    D = M11 * M33 - M13 * M13
    E = M12 * M13 - M11 * M23
    F = M11 * M22 - M12 * M12
    det = M11 * A + M12 * B + M13 * C
    a1 = (A * b0 + B * b1 + C * b2) / det
    a2 = (B * b0 + D * b1 + E * b2) / det
    a3 = (C * b0 + E * b1 + F * b2) / det
    return a1, a2, a3, u2, u3, u1


@njit(cache=True, fastmath=False, inline="always", nogil=True)
def _zmp_and_momentum(
    x: Array, tr: tuple[float, ...], p: Array, a1: float, a2: float, a3: float
) -> tuple[float, float]:  # pragma: no cover - compiled
    """ZMP (Model.zmp, m, anterior-positive) and L (Eq. 13) of the plant at state x with accelerations a."""
    c1, s1, c2, s2, c3, s3, c12, s12, c123, s123, c23, s23 = tr
    p1, p2, p3 = p[_P_PHI], p[_P_PHI + 1], p[_P_PHI + 2]
    p4, p5, p6 = p[_P_PHI + 3], p[_P_PHI + 4], p[_P_PHI + 5]
    l1, l2, g = p[_P_L1], p[_P_L2], p[_P_G]
    d1, d2, d3 = x[3], x[4], x[5]
    w1 = d1
    w2 = d1 + d2
    w3 = w2 + d3
    r1 = p2 + l1 * p3 * c2 + l1 * p5 * c23
    r2 = p4 + l1 * p3 * c2 + l2 * p5 * c3
    r3 = p6 + l1 * p5 * c23 + l2 * p5 * c3
    L = r1 * w1 + r2 * w2 + r3 * w3
    # tau = dL/dt - L', dP = d^2/dt^2 sum m_k C_k
    wd1 = a1
    wd2 = a1 + a2
    wd3 = wd2 + a3
    dc2 = -s2 * d2
    dc3 = -s3 * d3
    dc23 = -s23 * (d2 + d3)
    dr1 = l1 * p3 * dc2 + l1 * p5 * dc23
    dr2 = l1 * p3 * dc2 + l2 * p5 * dc3
    dr3 = l1 * p5 * dc23 + l2 * p5 * dc3
    Ldot = r1 * wd1 + r2 * wd2 + r3 * wd3 + dr1 * w1 + dr2 * w2 + dr3 * w3
    Lp0 = -g * (p1 * c1 + p3 * c12 + p5 * c123)
    tau = Ldot - Lp0
    ax = p1 * (-s1 * wd1 - c1 * w1**2) + p3 * (-s12 * wd2 - c12 * w2**2) + p5 * (-s123 * wd3 - c123 * w3**2)
    ay = p1 * (c1 * wd1 - s1 * w1**2) + p3 * (c12 * wd2 - s12 * w2**2) + p5 * (c123 * wd3 - s123 * w3**2)
    zmp = -(tau - p[_P_H] * ax) / (ay + p[_P_MASS] * g)
    return zmp, L


@njit(cache=True, fastmath=False, nogil=True)
def _eval(x: Array, p: Array, c: Array, out: Array) -> None:  # pragma: no cover - compiled
    """out[0:3] = qdd, out[3:5] = saturated [u2, u3], out[5] = u1, out[6] = ZMP (m), out[7] = L."""
    tr = _trig(x[0], x[1], x[2])
    u2, u3 = _control(x, tr, c)
    a1, a2, a3, u2, u3, u1 = _accel(x, tr, p, u2, u3)
    zmp, L = _zmp_and_momentum(x, tr, p, a1, a2, a3)
    out[0] = a1
    out[1] = a2
    out[2] = a3
    out[3] = u2
    out[4] = u3
    out[5] = u1
    out[6] = zmp
    out[7] = L


@njit(cache=True, fastmath=False, inline="always", nogil=True)
def _deriv(x: Array, p: Array, c: Array, k: Array) -> None:  # pragma: no cover - compiled
    """k = f(x) of the closed loop, without the outputs (the RK4 stages that are not samples)."""
    tr = _trig(x[0], x[1], x[2])
    u2, u3 = _control(x, tr, c)
    a1, a2, a3, _, _, _ = _accel(x, tr, p, u2, u3)
    k[0] = x[3]
    k[1] = x[4]
    k[2] = x[5]
    k[3] = a1
    k[4] = a2
    k[5] = a3


@njit(cache=True, fastmath=False, nogil=True)
def eval_batch(X: Array, p: Array, c: Array) -> Array:  # pragma: no cover - compiled
    """:func:`_eval` at each row of X (N, 6): columns qdd (3), u2, u3, u1, ZMP, L."""
    n = X.shape[0]
    out = np.empty((n, 8))
    for i in range(n):
        _eval(X[i], p, c, out[i])
    return out


@njit(cache=True, fastmath=False, nogil=True)
def rhs_single(x: Array, p: Array, c: Array) -> Array:  # pragma: no cover - compiled
    """``f(x)`` of one state (6,), for scipy reference integrations of the compiled loop."""
    k = np.empty(6)
    _deriv(x, p, c, k)
    return k


@njit(cache=True, fastmath=False, inline="always", nogil=True)
def _held_eval(x: Array, p: Array, u2: float, u3: float, out: Array) -> None:  # pragma: no cover - compiled
    tr = _trig(x[0], x[1], x[2])
    a1, a2, a3, u2s, u3s, u1 = _accel(x, tr, p, u2, u3)
    zmp, L = _zmp_and_momentum(x, tr, p, a1, a2, a3)
    out[0] = a1
    out[1] = a2
    out[2] = a3
    out[3] = u2s
    out[4] = u3s
    out[5] = u1
    out[6] = zmp
    out[7] = L


@njit(cache=True, fastmath=False, nogil=True)
def eval_held(X: Array, P: Array, U: Array) -> Array:  # pragma: no cover - compiled
    """The plant row ``P[i]`` (:func:`pack_plant`) at X[i] (6,) with actuator torques U[i] (2,): as eval_batch."""
    n = X.shape[0]
    out = np.empty((n, 8))
    for i in range(n):
        _held_eval(X[i], P[i], U[i, 0], U[i, 1], out[i])
    return out


@njit(cache=True, fastmath=False, inline="always", nogil=True)
def _held_deriv(x: Array, p: Array, u2: float, u3: float, k: Array) -> None:  # pragma: no cover - compiled
    tr = _trig(x[0], x[1], x[2])
    a1, a2, a3, _, _, _ = _accel(x, tr, p, u2, u3)
    k[0] = x[3]
    k[1] = x[4]
    k[2] = x[5]
    k[3] = a1
    k[4] = a2
    k[5] = a3


@njit(cache=True, fastmath=False, nogil=True)
def step_held(X: Array, P: Array, U: Array, h: float) -> Array:  # pragma: no cover - compiled
    """One classical RK4 step of length ``h`` for each row, torques U (n, 2) held over the step."""
    n = X.shape[0]
    Xn = np.empty((n, 6))
    xs = np.empty(6)
    k1 = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    for i in range(n):
        x = X[i]
        p = P[i]
        u2 = U[i, 0]
        u3 = U[i, 1]
        _held_deriv(x, p, u2, u3, k1)
        for j in range(6):
            xs[j] = x[j] + 0.5 * h * k1[j]
        _held_deriv(xs, p, u2, u3, k2)
        for j in range(6):
            xs[j] = x[j] + 0.5 * h * k2[j]
        _held_deriv(xs, p, u2, u3, k3)
        for j in range(6):
            xs[j] = x[j] + h * k3[j]
        _held_deriv(xs, p, u2, u3, k4)
        for j in range(6):
            Xn[i, j] = x[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    return Xn


@njit(cache=True, fastmath=False, nogil=True)
def run_trajectory(x0: Array, p: Array, c: Array, dt: float, n_steps: int, every: int) -> Array:  # pragma: no cover
    """States of one closed-loop run, RK4 at ``dt``, every ``every``-th step: (n_steps // every + 1, 6).

    The same steps as :func:`~orthosis_cli.sim.integrate.rk4` on the numpy closed loop.
    """
    out = np.empty((n_steps // every + 1, 6))
    x = x0.copy()
    xs = np.empty(6)
    k1 = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    h2 = 0.5 * dt
    out[0] = x
    for step in range(1, n_steps + 1):
        _deriv(x, p, c, k1)
        for j in range(6):
            xs[j] = x[j] + h2 * k1[j]
        _deriv(xs, p, c, k2)
        for j in range(6):
            xs[j] = x[j] + h2 * k2[j]
        _deriv(xs, p, c, k3)
        for j in range(6):
            xs[j] = x[j] + dt * k3[j]
        _deriv(xs, p, c, k4)
        for j in range(6):
            x[j] = x[j] + (dt / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        if step % every == 0:
            out[step // every] = x
    return out


@njit(cache=True, fastmath=False, nogil=True)
def run_cells(X0: Array, P: Array, C: Array, pi: Array, ci: Array, s: Array) -> Array:  # pragma: no cover - compiled
    """RK4 at fixed ``dt`` for each initial state in X0 (N, 6), metrics streamed at every step.

    Cell ``i`` runs the plant ``P[pi[i]]`` under the controller ``C[ci[i]]`` with the
    settings ``s`` (:func:`settings`).  Samples are taken at t_k = k dt, k = 0..n_steps,
    as ``simulate`` does with a 1/dt output rate.  Per cell, the result row holds (see
    :data:`CELL_FIELDS`): peak |u2|, |u3| (saturated), max q2, max |q - q0| over joints,
    ZMP min and max, number of samples outside the support region, index of the last
    sample outside the settling band (-1 if none), the number of samples taken, the step
    at which the cell stopped and the sample of its first failure (-1 if none).

    With ``early_stop`` a cell stops when its outcome is decided:

    * destabilised (a joint beyond ``destab_rad`` of upright): final;
    * settled at rest: every joint within ``band_rad - rest_margin_rad`` of upright,
      every speed below ``rest_speed``, the knee not hyperextended beyond
      ``hyper_rad - rest_margin_rad``, both torques ``rest_torque_margin`` below
      their peaks and the ZMP inside the support region.  From there the motion
      left is a slow creep towards the friction/bias equilibrium, which cannot
      leave the band, raise a peak or move the ZMP out; the viability tests pin
      this against full-length tight-tolerance integration.

    With ``stop_at_failure`` a cell also stops at its first failure.
    """
    n = X0.shape[0]
    res = np.empty((n, N_FIELDS))
    dt = s[_S_DT]
    n_steps = int(s[_S_STEPS])
    band_rad = s[_S_BAND]
    destab_rad = s[_S_DESTAB]
    hyper_rad = s[_S_HYPER]
    early_stop = s[_S_EARLY] != 0.0
    rest_speed = s[_S_REST_SPEED]
    rest_margin_rad = s[_S_REST_MARGIN]
    rest_torque_margin = s[_S_REST_TORQUE]
    stop_at_failure = s[_S_STOP_AT_FAILURE] != 0.0
    x = np.empty(6)
    xs = np.empty(6)
    k1 = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    h2 = 0.5 * dt
    for cell in range(n):
        p = P[pi[cell]]
        c = C[ci[cell]]
        heel = p[_P_HEEL]
        toe = p[_P_TOE]
        for j in range(6):
            x[j] = X0[cell, j]
        pk2 = 0.0
        pk3 = 0.0
        maxq2 = -np.inf
        maxdev = 0.0
        zmin = np.inf
        zmax = -np.inf
        nout = 0
        last_out = -1
        first_fail = -1
        ns = 0
        stopped = n_steps
        for step in range(n_steps + 1):
            # the sample at t = step * dt; its evaluation is also RK4's first stage
            tr = _trig(x[0], x[1], x[2])
            u2, u3 = _control(x, tr, c)
            a1, a2, a3, u2, u3, _ = _accel(x, tr, p, u2, u3)
            z, _ = _zmp_and_momentum(x, tr, p, a1, a2, a3)
            au2 = abs(u2)
            au3 = abs(u3)
            if au2 > pk2:
                pk2 = au2
            if au3 > pk3:
                pk3 = au3
            if x[1] > maxq2:
                maxq2 = x[1]
            dev = max(abs(x[0] - math.pi / 2), abs(x[1]), abs(x[2]))
            if dev > maxdev:
                maxdev = dev
            if z < zmin:
                zmin = z
            if z > zmax:
                zmax = z
            inside = z >= heel and z <= toe
            if not inside:
                nout += 1
            if dev > band_rad:
                last_out = step
            ns += 1
            failed = x[1] >= hyper_rad or not inside or dev > destab_rad
            if failed and first_fail < 0:
                first_fail = step
            if step == n_steps:
                break
            if stop_at_failure and failed:
                stopped = step
                break
            if early_stop:
                if dev > destab_rad:
                    stopped = step
                    break
                if (
                    dev < band_rad - rest_margin_rad
                    and max(abs(x[3]), abs(x[4]), abs(x[5])) < rest_speed
                    and x[1] < hyper_rad - rest_margin_rad
                    and au2 < pk2 - rest_torque_margin
                    and au3 < pk3 - rest_torque_margin
                    and inside
                ):
                    stopped = step
                    break
            # RK4.  The stages are written out here rather than shared with run_trajectory: a shared
            # helper (inlined or not) measured 15-20% slower per cell, and this loop is the map's cost.
            k1[0] = x[3]
            k1[1] = x[4]
            k1[2] = x[5]
            k1[3] = a1
            k1[4] = a2
            k1[5] = a3
            for j in range(6):
                xs[j] = x[j] + h2 * k1[j]
            _deriv(xs, p, c, k2)
            for j in range(6):
                xs[j] = x[j] + h2 * k2[j]
            _deriv(xs, p, c, k3)
            for j in range(6):
                xs[j] = x[j] + dt * k3[j]
            _deriv(xs, p, c, k4)
            for j in range(6):
                x[j] = x[j] + (dt / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        res[cell, 0] = pk2
        res[cell, 1] = pk3
        res[cell, 2] = maxq2
        res[cell, 3] = maxdev
        res[cell, 4] = zmin
        res[cell, 5] = zmax
        res[cell, 6] = nout
        res[cell, 7] = last_out
        res[cell, 8] = ns
        res[cell, 9] = stopped
        res[cell, 10] = first_fail
    return res
