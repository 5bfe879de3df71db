r"""Time-varying LQR along a plan: linearisation at each knot and the finite-horizon Riccati sweep.

About the reference :math:`(x_{ref}(t), u_{ref}(t))` the error :math:`\delta x = x - x_{ref}` obeys
:math:`\dot{\delta x} \approx A(t)\,\delta x + B(t)\,\delta u` with

.. math::

    A(t) = \partial f/\partial x,\quad B(t) = \partial f/\partial u \quad\text{at}\quad (x_{ref}(t), u_{ref}(t)),

:math:`f` being :meth:`Plant.accel <orthosis_cli.model.plant.Plant.accel>` (with :math:`\dot q`).  The
cost :math:`\int_0^T \delta x^\top Q\,\delta x + \delta u^\top R\,\delta u\,dt + \delta x(T)^\top P_T\,\delta x(T)`
is minimised by :math:`\delta u = -K(t)\,\delta x`, :math:`K = R^{-1} B^\top P`, with :math:`P` the solution of

.. math::

    -\dot P = A^\top P + P A - P B R^{-1} B^\top P + Q,\qquad P(T) = P_T,

integrated backwards from :math:`P_T`, the upright LQR's cost-to-go: the stabilising solution of the
continuous algebraic Riccati equation of :func:`orthosis_cli.control.linearize.linear_plant` (the
tool's upright LQR, :func:`orthosis_cli.control.lqr.lqr_gain`).

**The linearisation** is CasADi's exact (automatic) Jacobian of the same symbolic
:meth:`Plant.accel` that the collocation constrains (:func:`orthosis_cli.model.symbolic.dynamics_function`),
not finite differences of the numpy path: the plant's smoothed Coulomb friction (width 0.05 rad/s)
and ankle-damping switch (0.002 rad) have slopes that change over tiny intervals, where a finite
difference's step would decide the answer; the Jacobian has no step, and it is the linearisation of
the very function the plan satisfies.  It is pinned to central differences of the numpy
``Plant.accel`` away from those switches (``tests/test_plan.py``).

**The sweep**: between knots :math:`A` and :math:`B` are interpolated linearly in :math:`t`, and the
ODE in the reversed time :math:`\tau = T - t` is integrated by ``scipy.integrate.solve_ivp``
(``LSODA`` at ``rtol = atol = 1e-10`` by default).  On the Sect. 4.1 crouch's 1001 knots it agreed
with ``DOP853`` at ``1e-12`` to 2.6e-8 of the largest gain in 1.8 s, where ``DOP853`` at ``1e-10`` took
3.2 s and was 3.9e-6 off: the linearisation has entries of several thousand 1/s (the foot's stiffness
over the shank's inertia, the smoothed Coulomb slope at rest), which limit an explicit method's step,
and ``A(t)`` has a kink at every knot (``benchmarks/bench_plan.py``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from orthosis_cli.control.linearize import linear_plant
from orthosis_cli.control.lqr import lqr_gain, open_loop
from orthosis_cli.errors import SynthesisError
from orthosis_cli.model import Model
from orthosis_cli.model.plant import Plant, PlantOptions
from orthosis_cli.model.symbolic import dynamics_function
from orthosis_cli.plan.config import PlanConfig, TVLQRConfig
from orthosis_cli.savable.transcription import Solution, Transcription

Array = NDArray[Any]

#: upright at rest: the state the upright LQR regulates to
X_UPRIGHT = np.array([math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])


def linearisation(model: Model, options: PlantOptions) -> Any:
    """``J(x, u) -> (A, B)``: CasADi's Jacobians of ``[qd, Plant.accel(q, qd, u)]``, 6x6 and 6x2.

    Parameters
    ----------
    model : Model
        The model.
    options : PlantOptions
        The plant's options (those of the plan).
    """
    F = dynamics_function(model, Plant(model, options))
    x = ca.SX.sym("x", 6)
    u = ca.SX.sym("u", 2)
    xdot, _ = F(x, u, 0.0, 0.0)
    return ca.Function("orthosis_linearisation", [x, u], [ca.jacobian(xdot, x), ca.jacobian(xdot, u)])


def linearise(J: Any, x: Array, u: Array) -> tuple[Array, Array]:
    """``A`` (n, 6, 6) and ``B`` (n, 6, 2) of :func:`linearisation` at n states and torques.

    Parameters
    ----------
    J : casadi.Function
        What :func:`linearisation` returned.
    x : ndarray
        States, (n, 6).
    u : ndarray
        Torques, (n, 2).
    """
    xa, ua = np.atleast_2d(x), np.atleast_2d(u)
    n = xa.shape[0]
    A, B = J.map(n)(xa.T, ua.T)
    # map concatenates the n results horizontally: column block k is knot k
    A = np.asarray(A, dtype=float).reshape(6, n, 6).transpose(1, 0, 2)
    B = np.asarray(B, dtype=float).reshape(6, n, 2).transpose(1, 0, 2)
    return A, B


def upright_lqr(model: Model, cfg: TVLQRConfig, options: PlantOptions) -> tuple[Array, Array]:
    """The upright LQR: ``(K_inf, P_inf)`` of the continuous ARE at upright with the terminal weights.

    Raises :class:`~orthosis_cli.errors.SynthesisError` when it has no stabilising solution.

    Parameters
    ----------
    model : Model
        The model.
    cfg : TVLQRConfig
        ``terminal_Q``, ``terminal_R`` (or ``Q``, ``R``) and ``terminal_friction_mode``.
    options : PlantOptions
        The plant's options (its foot stiffness enters the upright linearisation).
    """
    _, _, Qf, Rf = cfg.weights()
    A, B = open_loop(linear_plant(model, cfg.terminal_friction_mode, foot=options.ankle_stiffness))
    return lqr_gain(A, B, Qf, Rf)


def riccati_sweep(
    t: Array,
    A: Array,
    B: Array,
    Q: Array,
    R: Array,
    P_T: Array,
    method: str = "LSODA",
    rtol: float = 1e-10,
    atol: float = 1e-10,
) -> Array:
    """P (n, 6, 6) at the knots ``t``: the Riccati ODE integrated backwards from ``P(t[-1]) = P_T``.

    ``A`` and ``B`` are linear in time between the knots.  The result is symmetrised.

    Parameters
    ----------
    t : ndarray
        The knots, s, increasing, (n,).
    A, B : ndarray
        The linearisation at each knot, (n, 6, 6) and (n, 6, 2).
    Q, R : ndarray
        The running weights, 6x6 and 2x2.
    P_T : ndarray
        The terminal cost-to-go, 6x6.
    method : str
        ``solve_ivp``'s method.
    rtol, atol : float
        Its tolerances.
    """
    from scipy.integrate import solve_ivp

    Rinv = np.linalg.inv(R)
    T = float(t[-1])
    last = t.size - 2

    def rhs(tau: float, p: Array) -> Array:
        s = T - tau
        i = min(max(int(np.searchsorted(t, s, side="right")) - 1, 0), last)
        w = (s - t[i]) / (t[i + 1] - t[i])
        a = (1.0 - w) * A[i] + w * A[i + 1]
        b = (1.0 - w) * B[i] + w * B[i + 1]
        P = p.reshape(6, 6)
        PB = P @ b
        return (a.T @ P + P @ a - PB @ Rinv @ PB.T + Q).ravel()

    # an implicit method's trial iterates can overflow on the way; the result is checked below
    with np.errstate(over="ignore", invalid="ignore"):
        sol = solve_ivp(
            rhs, (0.0, T), np.asarray(P_T, dtype=float).ravel(), method=method, t_eval=T - t[::-1], rtol=rtol, atol=atol
        )
    if sol.status != 0 or sol.y.shape[1] != t.size or not np.all(np.isfinite(sol.y)):
        raise SynthesisError(f"the Riccati sweep failed ({method}: {sol.message})")
    P = sol.y.T[::-1].reshape(-1, 6, 6)
    return 0.5 * (P + P.transpose(0, 2, 1))


def gains(B: Array, P: Array, R: Array) -> Array:
    """``K = R^-1 B^T P`` at each knot, (n, 2, 6).

    Parameters
    ----------
    B : ndarray
        Input matrices, (n, 6, 2).
    P : ndarray
        Riccati solutions, (n, 6, 6).
    R : ndarray
        The input weight, 2x2.
    """
    return np.asarray(np.linalg.solve(R, B.transpose(0, 2, 1) @ P))


@dataclass(frozen=True)
class TVLQR:
    """The tables of a plan's tracking law and the upright LQR that follows it."""

    t: Array  # (n,) s
    x_ref: Array  # (n, 6)
    u_ref: Array  # (n, 2)
    A: Array  # (n, 6, 6)
    B: Array  # (n, 6, 2)
    P: Array  # (n, 6, 6)
    K: Array  # (n, 2, 6)
    K_upright: Array  # (2, 6)
    P_upright: Array  # (6, 6)
    seconds: float

    @property
    def final_gain_difference(self) -> float:
        """``max |K(T) - K_inf| / max |K_inf|``: B at the plan's end state against B at upright."""
        return float(np.abs(self.K[-1] - self.K_upright).max() / np.abs(self.K_upright).max())


def reference(tr: Transcription, sol: Solution, t: Array) -> tuple[Array, Array]:
    """``(x_ref, u_ref)`` at times ``t``: the collocation polynomials and the linear torques.

    Parameters
    ----------
    tr : Transcription
        The transcription that solved ``sol``.
    sol : Solution
        The plan's optimum.
    t : ndarray
        Times in the horizon, s.
    """
    x = tr.states(sol, t)
    u = np.stack([np.interp(t, sol.t, sol.u[:, j]) for j in range(2)], axis=1)
    return x, u


def tvlqr(model: Model, cfg: PlanConfig, tr: Transcription, sol: Solution) -> TVLQR:
    """The TVLQR tables of a plan on the knots of ``cfg.tvlqr.knot_dt_s``.

    Parameters
    ----------
    model : Model
        The model.
    cfg : PlanConfig
        The plant options and the ``tvlqr`` section.
    tr : Transcription
        The transcription that solved ``sol``.
    sol : Solution
        The plan's optimum.
    """
    start = time.perf_counter()
    c = cfg.tvlqr
    t = cfg.knots
    x_ref, u_ref = reference(tr, sol, t)
    A, B = linearise(linearisation(model, cfg.plant), x_ref, u_ref)
    Q, R, _, _ = c.weights()
    K_inf, P_inf = upright_lqr(model, c, cfg.plant)
    P = riccati_sweep(t, A, B, Q, R, P_inf, c.riccati_method, c.rtol, c.atol)
    K = gains(B, P, R)
    return TVLQR(t, x_ref, u_ref, A, B, P, K, K_inf, P_inf, time.perf_counter() - start)
