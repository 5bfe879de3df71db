r"""The compiled copy of the closed loop of Fig. 8, for the batch engines.

A viability map is thousands of 5 s simulations.  The numpy path
(:class:`~orthosis_cli.sim.integrate.ClosedLoop`) costs about 8 ms per cell even
batched, dominated by array temporaries of size 3; the compiled loop runs a cell
in about 2 ms, keeps the metrics as running maxima instead of storing the
trajectory, and stops a cell once its outcome is decided.  The rig's standing
legs (:func:`step_held`) and ``simulate`` (:func:`run_trajectory`) step the same
code.

The loop is C (``_kernel.c``, built with the package; no fast-math, no fused
multiply-adds) called through :mod:`ctypes`.  It replaced a numba copy of the
same code: loading that cost every command 0.55 s before its first step (0.25 s
to import numba, 0.3 s to set up LLVM for the cached code), more than a whole
5 s trajectory takes, and a fresh install compiled it for tens of seconds on its
first run.  ctypes releases the GIL during each call, so cells run on threads.

The closed loop travels as three float vectors laid out by offsets that the C
file defines (:data:`LAYOUT`): the plant (:func:`pack_plant`), the controller
(:func:`pack_controller`) and the engine's settings (:func:`settings`).  The
plant and the controller are separate because the controller's model need not
be the plant's (a robustness run perturbs the plant only).  Every term is the
scalar form of a function of :mod:`orthosis_cli.model` or
:mod:`orthosis_cli.control.controllers`.  The copy is pinned to the numpy path
by ``tests/test_integrate.py`` (accelerations, torques and ZMP to about 1e-12
relative at random states, RK4 step for step), and its classifications to
tight-tolerance adaptive integration by ``tests/test_viability.py``.
"""

from __future__ import annotations

import ctypes
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.control.controllers import Controller
from orthosis_cli.errors import ConfigError
from orthosis_cli.model.plant import Plant
from orthosis_cli.sim import _kernel  # type: ignore[attr-defined]

Array = NDArray[Any]

_lib = ctypes.CDLL(_kernel.__file__)
_i64 = ctypes.c_int64
_double = ctypes.c_double
_arr = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
_idx = np.ctypeslib.ndpointer(dtype=np.int64, flags="C_CONTIGUOUS")
_lib.okr_layout.restype = _i64
_lib.okr_layout.argtypes = [_idx, _i64]
_lib.okr_lanes.restype = _i64
_lib.okr_lanes.argtypes = [_i64]
_lib.okr_eval_batch.argtypes = [_i64, _arr, _arr, _arr, _arr, _arr]
_lib.okr_rhs.argtypes = [_double, _arr, _arr, _arr, _arr]
_lib.okr_eval_held.argtypes = [_i64, _arr, _arr, _arr, _arr]
_lib.okr_step_held.argtypes = [_i64, _arr, _arr, _arr, _double, _arr]
_lib.okr_run_trajectory.argtypes = [_arr, _arr, _arr, _arr, _arr, _i64, _arr, _arr]
_lib.okr_run_cells.argtypes = [_i64, _arr, _arr, _arr, _arr, _idx, _idx, _idx, _arr, _arr, _i64, _i64]
_lib.okr_noise.argtypes = [_arr, _i64, _arr]
for _f in (
    _lib.okr_noise,
    _lib.okr_eval_batch,
    _lib.okr_rhs,
    _lib.okr_eval_held,
    _lib.okr_step_held,
    _lib.okr_run_trajectory,
    _lib.okr_run_cells,
):
    _f.restype = None

#: the names of the C file's layout constants, in the order of its LAYOUT table
LAYOUT_NAMES = (
    "P_PHI", "P_L1", "P_L2", "P_G", "P_ANKLE", "P_FR", "P_QR", "P_QR_W", "P_SGN_W", "P_FLAGS", "P_LIMIT", "P_MASS",
    "P_H", "P_HEEL", "P_TOE", "P_KSTOP", "N_PLANT", "CTRL_PASSIVE", "CTRL_MBC", "CTRL_LINEAR", "C_CODE", "C_GAINS",
    "C_PHI", "C_L1", "C_L2", "C_G", "C_KI", "C_ILIM", "C_ULIM", "C_KNU", "C_FOOT_IN_MOMENTUM", "C_ANKLE", "N_CTRL",
    "MAX_PUSHES", "R_SEED", "R_NOISE_Q", "R_NOISE_QD", "R_NOISE_U", "R_LAG", "R_DELAY", "R_NPUSH", "R_PUSH", "N_PERT",
    "DELAY_RING", "S_DT", "S_STEPS", "S_BAND", "S_DESTAB", "S_HYPER", "S_EARLY", "S_REST_SPEED", "S_REST_MARGIN",
    "S_REST_TORQUE", "S_STOP_AT_FAILURE", "S_FAIL_TORQUE", "S_ZMP_MIN_FZ", "N_SETTINGS", "N_FIELDS", "N_REC",
    "CTRL_TRACK", "C_TAB_N", "C_SAT", "TAB_ROW", "R_STEP0", "R_UA0",
)  # fmt: skip


def _layout() -> dict[str, int]:
    out = np.zeros(len(LAYOUT_NAMES), dtype=np.int64)
    n = int(_lib.okr_layout(out, out.size))
    if n != len(LAYOUT_NAMES):  # a library built from another version of _kernel.c
        raise RuntimeError(f"orthosis_cli.sim._kernel has {n} layout entries, expected {len(LAYOUT_NAMES)}: rebuild")
    return dict(zip(LAYOUT_NAMES, (int(v) for v in out), strict=True))


#: every offset and size of the packed vectors, as the C file defines them
LAYOUT = _layout()
N_PLANT, N_CTRL, N_PERT, N_SETTINGS = LAYOUT["N_PLANT"], LAYOUT["N_CTRL"], LAYOUT["N_PERT"], LAYOUT["N_SETTINGS"]
#: controller codes
CTRL_PASSIVE, CTRL_MBC, CTRL_LINEAR = LAYOUT["CTRL_PASSIVE"], LAYOUT["CTRL_MBC"], LAYOUT["CTRL_LINEAR"]
CTRL_TRACK = LAYOUT["CTRL_TRACK"]
#: doubles per knot of a tracking law's table, which follows its controller vector
TAB_ROW = LAYOUT["TAB_ROW"]
#: at most this many pushes per run, and the longest delay in steps
MAX_PUSHES = LAYOUT["MAX_PUSHES"]
MAX_DELAY_STEPS = LAYOUT["DELAY_RING"] - 2
#: how many cells this CPU advances at once (8 with AVX-512, 4 with AVX2, else 1)
LANES = int(_lib.okr_lanes(8))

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
    "final_dev_rad",
    "final_speed_rad_s",
    "peak_speed_rad_s",
)
N_FIELDS = len(CELL_FIELDS)
#: columns of :func:`run_trajectory`'s record: the state, the integrators, applied torques, qdd, ZMP, L
REC_FIELDS: tuple[str, ...] = ("q1", "q2", "q3", "qd1", "qd2", "qd3", "z1", "z2", "z3", "u1", "u2", "u3")
REC_FIELDS += ("qdd1", "qdd2", "qdd3", "zmp", "L", "u2_cmd", "u3_cmd")
if LAYOUT["N_FIELDS"] != N_FIELDS or LAYOUT["N_REC"] != len(REC_FIELDS):
    raise RuntimeError("orthosis_cli.sim._kernel writes other rows than this module reads: rebuild it")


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
    L = LAYOUT
    p = np.zeros(N_PLANT)
    p[L["P_PHI"] : L["P_PHI"] + 6] = m.geometry.phi
    p[L["P_L1"]], p[L["P_L2"]], p[L["P_G"]] = m.geometry.l1, m.geometry.l2, m.geometry.g
    p[L["P_ANKLE"] : L["P_ANKLE"] + 7] = (*ak.as_tuple(), m.ankle.theta_star)
    p[L["P_FR"] : L["P_FR"] + 8] = fr.as_tuple()
    p[L["P_QR"]] = a.ankle_damping_threshold_rad
    p[L["P_QR_W"]] = a.ankle_damping_switch_width_rad
    p[L["P_SGN_W"]] = a.sign_smoothing_rad_per_s
    p[L["P_FLAGS"] : L["P_FLAGS"] + 5] = (o.ankle_stiffness, o.ankle_damping, o.viscous, o.coulomb, o.bias)
    p[L["P_LIMIT"]] = math.inf if o.torque_limit_nm is None else o.torque_limit_nm
    p[L["P_MASS"]], p[L["P_H"]] = a.supported_mass, a.ankle_height_m
    p[L["P_HEEL"]], p[L["P_TOE"]] = a.support_heel_m, a.support_toe_m
    ks = o.knee_stop
    if ks.enabled:
        p[L["P_KSTOP"] : L["P_KSTOP"] + 3] = (
            math.radians(ks.angle_deg),
            ks.stiffness_nm_per_rad,
            ks.damping_nm_s_per_rad,
        )
    return p


def pack_controller(controller: Controller) -> Array:
    """A controller as the kernel's float vector, written by the law's own ``pack``.

    The vector starts as zeros with no integral or torque limits; each kind writes its law's code and
    coefficients (:mod:`orthosis_cli.control.kinds`), and a law with a ``kernel_table`` (a tracking
    law's knots) has it appended after the ``N_CTRL`` doubles.

    Parameters
    ----------
    controller : Controller
        A law of a registered kind.
    """
    c = np.zeros(N_CTRL)
    c[LAYOUT["C_ILIM"]] = math.inf
    c[LAYOUT["C_ULIM"]] = math.inf
    pack = getattr(controller, "pack", None)
    if pack is None:
        raise ConfigError(f"controller {getattr(controller, 'name', controller)!r}: not supported by the batch engine")
    pack(c, LAYOUT)
    table = getattr(controller, "kernel_table", None)
    return c if table is None else np.concatenate([c, np.asarray(table(), dtype=float)])


def pack_for_starts(controller: Controller, X0: ArrayLike) -> tuple[Array, Array]:
    """The controller rows the runs from ``X0`` (n, 6) use, and each run's row: ``(C, ci)``.

    A law that picks per start (a plan library's ``for_starts``) packs each law it picks once; any
    other law is one row for every run.  Rows are padded with zeros to the longest (a law reads only
    its own length).

    Parameters
    ----------
    controller : Controller
        The law.
    X0 : array_like
        The runs' initial states.
    """
    n = np.asarray(X0).reshape(-1, 6).shape[0]
    pick = getattr(controller, "for_starts", None)
    if pick is None:
        return pack_controller(controller)[None, :], np.zeros(n, dtype=np.int64)
    laws, ci = pick(X0)
    rows = [pack_controller(law) for law in laws]
    C = np.zeros((len(rows), max(r.size for r in rows)))
    for i, r in enumerate(rows):
        C[i, : r.size] = r
    return C, ci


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
    fail_torque_nm: float = math.inf,
    zmp_min_vertical_force_n: float = -math.inf,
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
    fail_torque_nm : float
        An applied actuator torque above this also counts as a failure (for
        ``first_failure_step`` and ``stop_at_failure``).
    zmp_min_vertical_force_n : float
        The ZMP counts as outside the support only while the ground's vertical reaction on the feet
        exceeds this (N); ``-inf`` (the default) judges it always.
    """
    L = LAYOUT
    s = np.zeros(N_SETTINGS)
    s[L["S_DT"]], s[L["S_STEPS"]], s[L["S_BAND"]] = dt, n_steps, band_rad
    s[L["S_DESTAB"]], s[L["S_HYPER"]] = destab_rad, hyper_rad
    s[L["S_EARLY"]], s[L["S_REST_SPEED"]], s[L["S_REST_MARGIN"]] = early_stop, rest_speed, rest_margin_rad
    s[L["S_REST_TORQUE"]], s[L["S_STOP_AT_FAILURE"]] = rest_torque_margin, stop_at_failure
    s[L["S_FAIL_TORQUE"]] = fail_torque_nm
    s[L["S_ZMP_MIN_FZ"]] = zmp_min_vertical_force_n
    return s


def perturbation(
    *,
    seed: int = 0,
    noise_q_rad: float = 0.0,
    noise_qd_rad_s: float = 0.0,
    noise_u_nm: float = 0.0,
    lag: float = 1.0,
    delay_steps: int = 0,
    pushes: tuple[tuple[int, float, float, float], ...] = (),
) -> Array:
    """A perturbation of a run as the kernel's vector; the defaults are none (the nominal run, bit for bit).

    Parameters
    ----------
    seed : int
        Seed of the noise (a counter-based hash of seed, step and channel: the same draws on any thread).
    noise_q_rad, noise_qd_rad_s : float
        Standard deviation of the Gaussian noise on the angles and speeds the controller sees, drawn
        once per step.
    noise_u_nm : float
        Standard deviation of the Gaussian noise on the applied actuator torques, once per step.
    lag : float
        ``k`` of the actuators' first-order lag, ``u <- u + k (u_cmd - u)`` per step (the command is
        taken at each step and held); 1 is no lag (the continuous law).
    delay_steps : int
        The controller sees the state this many steps ago (interpolated within a step).
    pushes : tuple of (joint, start_s, width_s, torque_nm)
        Torque pulses on joints 0 (ankle), 1 (knee) or 2 (hip), at most :data:`MAX_PUSHES`.
    """
    L = LAYOUT
    if not 0.0 < lag <= 1.0:
        raise ValueError(f"lag must be in (0, 1], got {lag}")
    if not 0 <= delay_steps <= MAX_DELAY_STEPS:
        raise ValueError(f"delay_steps must be in [0, {MAX_DELAY_STEPS}], got {delay_steps}")
    if len(pushes) > MAX_PUSHES:
        raise ValueError(f"at most {MAX_PUSHES} pushes, got {len(pushes)}")
    if not 0 <= seed < 2**53:
        raise ValueError(f"seed must be in [0, 2^53), got {seed}")
    r = np.zeros(N_PERT)
    r[L["R_SEED"]] = seed
    r[L["R_NOISE_Q"]], r[L["R_NOISE_QD"]], r[L["R_NOISE_U"]] = noise_q_rad, noise_qd_rad_s, noise_u_nm
    r[L["R_LAG"]] = lag
    r[L["R_DELAY"]] = delay_steps
    r[L["R_NPUSH"]] = len(pushes)
    for i, (joint, start, width, torque) in enumerate(pushes):
        r[L["R_PUSH"] + 4 * i : L["R_PUSH"] + 4 * i + 4] = (joint, start, width, torque)
    return r


#: no perturbation: the nominal run
NO_PERTURBATION = perturbation()


def continued(r: ArrayLike, step0: int, ua: ArrayLike) -> Array:
    """Perturbation ``r`` for a run that continues another from its step ``step0``.

    The noise's counter and the pushes' clock go on from ``step0``, and the lagged actuators start
    from the torques ``ua`` (2,) they had reached (a sampled law's period: :mod:`orthosis_cli.sim.sampled`).

    Parameters
    ----------
    r : array_like
        A :func:`perturbation`.
    step0 : int
        The first step's index in the whole run.
    ua : array_like
        The lagged actuators' torques [knee, hip] there, Nm (ignored without lag).
    """
    out = _as_f64(r).copy()
    out[LAYOUT["R_STEP0"]] = int(step0)
    out[LAYOUT["R_UA0"] : LAYOUT["R_UA0"] + 2] = np.asarray(ua, dtype=float)
    return out


def noise(r: ArrayLike, step: int) -> Array:
    """The kernel's noise at step ``step`` of the whole run under ``r``: the measured state's (6), the torques' (2).

    A sampled law's measurement is made outside the kernel, from the same draws a compiled law's would get.

    Parameters
    ----------
    r : array_like
        A :func:`perturbation`.
    step : int
        The step.
    """
    out = np.empty(8)
    _lib.okr_noise(_as_f64(r), int(step), out)
    return out


def _as_f64(a: ArrayLike) -> Array:
    return np.ascontiguousarray(a, dtype=np.float64)


def eval_batch(X: ArrayLike, p: ArrayLike, c: ArrayLike, t: ArrayLike | None = None) -> Array:
    """The closed loop at each row of X (N, 6): columns qdd (3), saturated u2, u3, the foot's u1, ZMP, L.

    Parameters
    ----------
    X : array_like
        States (N, 6).
    p, c : array_like
        The packed plant and controller.
    t : array_like, optional
        Each row's time (N,), s, for a time-varying law (default: 0).
    """
    Xa = _as_f64(X).reshape(-1, 6)
    n = Xa.shape[0]
    ta = np.zeros(n) if t is None else np.ascontiguousarray(np.broadcast_to(np.asarray(t, dtype=float), (n,)))
    out = np.empty((n, 8))
    _lib.okr_eval_batch(n, Xa, ta, _as_f64(p), _as_f64(c), out)
    return out


def rhs_single(x: ArrayLike, p: ArrayLike, c: ArrayLike, t: float = 0.0) -> Array:
    """``f(t, x)`` of one state (6,), for scipy reference integrations of the compiled loop.

    Parameters
    ----------
    x : array_like
        The state (6,).
    p, c : array_like
        The packed plant and controller.
    t : float
        The time, s (a time-varying law's clock).
    """
    out = np.empty(6)
    _lib.okr_rhs(float(t), _as_f64(x), _as_f64(p), _as_f64(c), out)
    return out


def eval_held(X: ArrayLike, P: ArrayLike, U: ArrayLike) -> Array:
    """The plant row ``P[i]`` (:func:`pack_plant`) at X[i] with actuator torques U[i]: columns as :func:`eval_batch`.

    Parameters
    ----------
    X : array_like
        States (n, 6).
    P : array_like
        Packed plants (n, N_PLANT), one per row.
    U : array_like
        Actuator torques [u2, u3] (n, 2), before saturation.
    """
    Xa = _as_f64(X)
    out = np.empty((Xa.shape[0], 8))
    _lib.okr_eval_held(Xa.shape[0], Xa, _as_f64(P), _as_f64(U), out)
    return out


def step_held(X: ArrayLike, P: ArrayLike, U: ArrayLike, h: float) -> Array:
    """One classical RK4 step of length ``h`` for each row, torques U (n, 2) held over the step.

    Parameters
    ----------
    X : array_like
        States (n, 6).
    P : array_like
        Packed plants (n, N_PLANT).
    U : array_like
        Actuator torques (n, 2), held over the step.
    h : float
        Step (s).
    """
    Xa = _as_f64(X)
    Xn = np.empty_like(Xa)
    _lib.okr_step_held(Xa.shape[0], Xa, _as_f64(P), _as_f64(U), float(h), Xn)
    return Xn


def run_trajectory(
    x0: ArrayLike,
    p: ArrayLike,
    c: ArrayLike,
    dt: float,
    n_steps: int,
    every: int,
    r: ArrayLike | None = None,
) -> Array:
    """One closed-loop run, RK4 at ``dt``, recorded every ``every``-th step: (n_steps // every + 1, 19).

    Columns :data:`REC_FIELDS`: the state, the integrator states, the applied torques [u1, u2, u3],
    the accelerations, the ZMP, L, and the law's commands [u2, u3] (before lag, noise and saturation).
    The steps are those of :func:`~orthosis_cli.sim.integrate.rk4` on the numpy closed loop.

    Parameters
    ----------
    x0 : array_like
        The initial state (6,).
    p, c : array_like
        The packed plant and controller.
    dt : float
        Step (s).
    n_steps : int
        Steps to run.
    every : int
        Record every ``every``-th step (the first row is the start).
    r : array_like, optional
        A :func:`perturbation` (default: none).
    """
    if every < 1 or n_steps < 0:
        raise ValueError(f"run_trajectory: every >= 1 and n_steps >= 0, got {every}, {n_steps}")
    rec = np.empty((n_steps // every + 1, len(REC_FIELDS)))
    res = np.empty(N_FIELDS)
    s = settings(float(dt), int(n_steps), math.inf, math.inf, math.inf)
    rr = NO_PERTURBATION if r is None else _as_f64(r)
    _lib.okr_run_trajectory(_as_f64(x0), _as_f64(p), _as_f64(c), rr, s, int(every), rec, res)
    return rec


def run_cells(
    X0: ArrayLike,
    P: ArrayLike,
    C: ArrayLike,
    pi: ArrayLike,
    ci: ArrayLike,
    s: ArrayLike,
    R: ArrayLike | None = None,
    ri: ArrayLike | None = None,
    *,
    lanes: int | None = None,
) -> Array:
    """RK4 at fixed ``dt`` for each initial state in X0 (N, 6), metrics streamed at every step.

    Cell ``i`` runs the plant ``P[pi[i]]`` under the controller ``C[ci[i]]`` and the
    perturbation ``R[ri[i]]`` with the settings ``s`` (:func:`settings`).  Samples are
    taken at t_k = k dt, k = 0..n_steps, as ``simulate`` does with a 1/dt output rate.
    Per cell, the result row holds (see :data:`CELL_FIELDS`): peak |u2|, |u3| (applied),
    max q2, max |q - q0| over joints, ZMP min and max, number of samples outside the
    support region, index of the last sample outside the settling band (-1 if none), the
    number of samples taken, the step at which the cell stopped, the sample of its first
    failure (-1 if none), the deviation and speed at its last sample, and the peak speed of
    the actuated joints (knee and hip), which the device's speed limit bounds.

    With ``early_stop`` a cell stops when its outcome is decided:

    * destabilised (a joint beyond ``destab_rad`` of upright): final;
    * settled at rest (a law without integral action only): every joint within
      ``band_rad - rest_margin_rad`` of upright, every speed below ``rest_speed``, the
      knee not hyperextended beyond ``hyper_rad - rest_margin_rad``, both torques
      ``rest_torque_margin`` below their peaks and the ZMP inside the support region.
      From there the motion left is a slow creep towards the friction/bias equilibrium,
      which cannot leave the band, raise a peak or move the ZMP out; the viability tests
      pin this against full-length tight-tolerance integration.

    With ``stop_at_failure`` a cell also stops at its first failure.

    Cells advance ``lanes`` at a time (default :data:`LANES`), in blocks padded to full
    width, so a cell's result does not depend on the batch it ran in.

    Parameters
    ----------
    X0 : array_like
        Initial states (N, 6).
    P, C : array_like
        Packed plants (n_p, N_PLANT) and controllers (n_c, N_CTRL).
    pi, ci : array_like
        Each cell's plant and controller row (N,), integers.
    s : array_like
        The settings vector.
    R : array_like, optional
        Perturbations (n_r, N_PERT); default: none.
    ri : array_like, optional
        Each cell's perturbation row (default: row 0).
    lanes : int, optional
        1, 4 or 8 (at most :data:`LANES`).
    """
    X0a = _as_f64(X0).reshape(-1, 6)
    Pa = _as_f64(P).reshape(-1, N_PLANT)
    Cf = _as_f64(C)
    Ca = Cf.reshape(-1, Cf.shape[-1] if Cf.ndim > 1 else Cf.size)
    if Ca.shape[1] < N_CTRL:
        raise ValueError(f"run_cells: controller rows of at least {N_CTRL} doubles, got {Ca.shape[1]}")
    Ra = NO_PERTURBATION[None, :] if R is None else _as_f64(R).reshape(-1, N_PERT)
    n = X0a.shape[0]
    pia = np.ascontiguousarray(pi, dtype=np.int64)
    cia = np.ascontiguousarray(ci, dtype=np.int64)
    ria = np.zeros(n, dtype=np.int64) if ri is None else np.ascontiguousarray(ri, dtype=np.int64)
    if pia.shape != (n,) or cia.shape != (n,) or ria.shape != (n,):
        raise ValueError(f"run_cells: one index per cell, got {pia.shape}, {cia.shape}, {ria.shape} for {n}")
    for name, idx, rows in (("plant", pia, Pa), ("controller", cia, Ca), ("perturbation", ria, Ra)):
        if n and (idx.min() < 0 or idx.max() >= rows.shape[0]):
            raise ValueError(f"run_cells: a {name} index is out of range")
    width = LANES if lanes is None else int(_lib.okr_lanes(int(lanes)))
    res = np.empty((n, N_FIELDS))
    _lib.okr_run_cells(n, X0a, Pa, Ca, Ra, pia, cia, ria, _as_f64(s), res, width, Ca.shape[1])
    return res
