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

from orthosis_cli.control.controllers import Controller, LinearController, MomentumController, PassiveController
from orthosis_cli.errors import ConfigError
from orthosis_cli.model.model import Model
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
_lib.okr_eval_batch.argtypes = [_i64, _arr, _arr, _arr, _arr]
_lib.okr_rhs.argtypes = [_arr, _arr, _arr, _arr]
_lib.okr_eval_held.argtypes = [_i64, _arr, _arr, _arr, _arr]
_lib.okr_step_held.argtypes = [_i64, _arr, _arr, _arr, _double, _arr]
_lib.okr_run_trajectory.argtypes = [_arr, _arr, _arr, _double, _i64, _i64, _arr]
_lib.okr_run_cells.argtypes = [_i64, _arr, _arr, _arr, _idx, _idx, _arr, _arr]
for _f in (_lib.okr_eval_batch, _lib.okr_rhs, _lib.okr_eval_held, _lib.okr_step_held, _lib.okr_run_trajectory):
    _f.restype = None
_lib.okr_run_cells.restype = None

#: the names of the C file's layout constants, in the order of its LAYOUT table
LAYOUT_NAMES = (
    "P_PHI", "P_L1", "P_L2", "P_G", "P_ANKLE", "P_FR", "P_QR", "P_QR_W", "P_SGN_W", "P_FLAGS", "P_LIMIT", "P_MASS",
    "P_H", "P_HEEL", "P_TOE", "N_PLANT", "CTRL_PASSIVE", "CTRL_MBC", "CTRL_LINEAR", "C_CODE", "C_GAINS", "C_PHI",
    "C_L1", "C_L2", "C_G", "N_CTRL", "S_DT", "S_STEPS", "S_BAND", "S_DESTAB", "S_HYPER", "S_EARLY", "S_REST_SPEED",
    "S_REST_MARGIN", "S_REST_TORQUE", "S_STOP_AT_FAILURE", "N_SETTINGS", "N_FIELDS",
)  # fmt: skip


def _layout() -> dict[str, int]:
    out = np.zeros(len(LAYOUT_NAMES), dtype=np.int64)
    n = int(_lib.okr_layout(out, out.size))
    if n != len(LAYOUT_NAMES):  # a library built from another version of _kernel.c
        raise RuntimeError(f"orthosis_cli.sim._kernel has {n} layout entries, expected {len(LAYOUT_NAMES)}: rebuild")
    return dict(zip(LAYOUT_NAMES, (int(v) for v in out), strict=True))


#: every offset and size of the packed vectors, as the C file defines them
LAYOUT = _layout()
_P_PHI, _P_L1, _P_L2, _P_G = LAYOUT["P_PHI"], LAYOUT["P_L1"], LAYOUT["P_L2"], LAYOUT["P_G"]
_P_ANKLE, _P_FR, _P_QR, _P_QR_W, _P_SGN_W = (LAYOUT[k] for k in ("P_ANKLE", "P_FR", "P_QR", "P_QR_W", "P_SGN_W"))
_P_FLAGS, _P_LIMIT, _P_MASS, _P_H = LAYOUT["P_FLAGS"], LAYOUT["P_LIMIT"], LAYOUT["P_MASS"], LAYOUT["P_H"]
_P_HEEL, _P_TOE = LAYOUT["P_HEEL"], LAYOUT["P_TOE"]
N_PLANT = LAYOUT["N_PLANT"]
#: controller codes
CTRL_PASSIVE, CTRL_MBC, CTRL_LINEAR = LAYOUT["CTRL_PASSIVE"], LAYOUT["CTRL_MBC"], LAYOUT["CTRL_LINEAR"]
_C_CODE, _C_GAINS, _C_PHI = LAYOUT["C_CODE"], LAYOUT["C_GAINS"], LAYOUT["C_PHI"]
_C_L1, _C_L2, _C_G = LAYOUT["C_L1"], LAYOUT["C_L2"], LAYOUT["C_G"]
N_CTRL = LAYOUT["N_CTRL"]
_S_DT, _S_STEPS, _S_BAND, _S_DESTAB, _S_HYPER = (
    LAYOUT[k] for k in ("S_DT", "S_STEPS", "S_BAND", "S_DESTAB", "S_HYPER")
)
_S_EARLY, _S_REST_SPEED, _S_REST_MARGIN = LAYOUT["S_EARLY"], LAYOUT["S_REST_SPEED"], LAYOUT["S_REST_MARGIN"]
_S_REST_TORQUE, _S_STOP_AT_FAILURE = LAYOUT["S_REST_TORQUE"], LAYOUT["S_STOP_AT_FAILURE"]
N_SETTINGS = LAYOUT["N_SETTINGS"]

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
if LAYOUT["N_FIELDS"] != N_FIELDS:
    raise RuntimeError("orthosis_cli.sim._kernel writes another result row: rebuild it")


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


def _as_f64(a: ArrayLike) -> Array:
    return np.ascontiguousarray(a, dtype=np.float64)


def eval_batch(X: ArrayLike, p: ArrayLike, c: ArrayLike) -> Array:
    """The closed loop at each row of X (N, 6): columns qdd (3), saturated u2, u3, the foot's u1, ZMP, L.

    Parameters
    ----------
    X : array_like
        States (N, 6).
    p, c : array_like
        The packed plant and controller.
    """
    Xa = _as_f64(X).reshape(-1, 6)
    out = np.empty((Xa.shape[0], 8))
    _lib.okr_eval_batch(Xa.shape[0], Xa, _as_f64(p), _as_f64(c), out)
    return out


def rhs_single(x: ArrayLike, p: ArrayLike, c: ArrayLike) -> Array:
    """``f(x)`` of one state (6,), for scipy reference integrations of the compiled loop.

    Parameters
    ----------
    x : array_like
        The state (6,).
    p, c : array_like
        The packed plant and controller.
    """
    out = np.empty(6)
    _lib.okr_rhs(_as_f64(x), _as_f64(p), _as_f64(c), out)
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


def run_trajectory(x0: ArrayLike, p: ArrayLike, c: ArrayLike, dt: float, n_steps: int, every: int) -> Array:
    """States of one closed-loop run, RK4 at ``dt``, every ``every``-th step: (n_steps // every + 1, 6).

    The same steps as :func:`~orthosis_cli.sim.integrate.rk4` on the numpy closed loop.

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
        Keep every ``every``-th state (the first is ``x0``).
    """
    if every < 1 or n_steps < 0:
        raise ValueError(f"run_trajectory: every >= 1 and n_steps >= 0, got {every}, {n_steps}")
    out = np.empty((n_steps // every + 1, 6))
    _lib.okr_run_trajectory(_as_f64(x0), _as_f64(p), _as_f64(c), float(dt), int(n_steps), int(every), out)
    return out


def run_cells(X0: ArrayLike, P: ArrayLike, C: ArrayLike, pi: ArrayLike, ci: ArrayLike, s: ArrayLike) -> Array:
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
    """
    X0a = _as_f64(X0).reshape(-1, 6)
    Pa = _as_f64(P).reshape(-1, N_PLANT)
    Ca = _as_f64(C).reshape(-1, N_CTRL)
    pia = np.ascontiguousarray(pi, dtype=np.int64)
    cia = np.ascontiguousarray(ci, dtype=np.int64)
    n = X0a.shape[0]
    if pia.shape != (n,) or cia.shape != (n,):
        raise ValueError(f"run_cells: one plant and one controller index per cell, got {pia.shape}, {cia.shape}")
    if n and (pia.min() < 0 or pia.max() >= Pa.shape[0] or cia.min() < 0 or cia.max() >= Ca.shape[0]):
        raise ValueError("run_cells: a plant or controller index is out of range")
    res = np.empty((n, N_FIELDS))
    _lib.okr_run_cells(n, X0a, Pa, Ca, pia, cia, _as_f64(s), res)
    return res
