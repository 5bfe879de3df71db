r"""The savable problem of one start as a nonlinear program (direct collocation, CasADi and IPOPT).

Unknowns: the state at the :math:`N + 1` interval boundaries and at the :math:`d` collocation points
of each interval, and the knee and hip torques at the boundaries (linear in between).  Constraints:

* the collocation equations of :math:`\dot x = f(x, u)` and continuity at the boundaries;
* :math:`|u| \le u_{max}` (piecewise linear, so the bound holds in between too);
* the knee's and hip's speeds within the actuators' speed limit at every boundary and collocation
  point (``speed_limit_deg_s``; the replay checks in between);
* at every boundary and collocation point: the knee below the hyperextension threshold, the vertical
  reaction non-negative and the ZMP in the support region, written without the division
  (:math:`x_{heel} f_y \le -(\tau - h f_x) \le x_{toe} f_y`);
* the final joint angles within the settling band about upright.

Objective: the torque effort :math:`\int_0^T u_2^2 + u_3^2\,dt`, exact for the linear torques.

:math:`f` is :meth:`Plant.accel <orthosis_cli.model.plant.Plant.accel>` and the ZMP is
:meth:`Model.zmp <orthosis_cli.model.model.Model.zmp>` evaluated on arrays of CasADi symbols: the
same code as every other path of the tool, so there is no third copy of the dynamics to pin.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from orthosis_cli.model import Model
from orthosis_cli.model.plant import Plant
from orthosis_cli.model.symbolic import dynamics_function
from orthosis_cli.savable.config import Margins, SavableConfig

Array = NDArray[Any]

Q0 = np.array([math.pi / 2, 0.0, 0.0])

#: IPOPT's return statuses, in the order their codes are stored (``names`` of ``/solver_status``)
STATUS_NAMES = (
    "Solve_Succeeded",
    "Solved_To_Acceptable_Level",
    "Infeasible_Problem_Detected",
    "Maximum_Iterations_Exceeded",
    "Restoration_Failed",
    "Error_In_Step_Computation",
    "Search_Direction_Becomes_Too_Small",
    "Diverging_Iterates",
    "Maximum_CpuTime_Exceeded",
    "Invalid_Number_Detected",
    "other",
)
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
INFEASIBLE = "Infeasible_Problem_Detected"


def status_code(status: str) -> int:
    """The stored code of an IPOPT return status (``other`` for one this tool does not list).

    Parameters
    ----------
    status : str
        IPOPT's ``return_status``.
    """
    return STATUS_NAMES.index(status) if status in STATUS_NAMES else len(STATUS_NAMES) - 1


def _collocation_matrices(degree: int, scheme: str) -> tuple[Array, Array, Array]:
    """Lagrange-basis derivative matrix C, end weights D and the points tau (with 0 first)."""
    tau = np.array([0.0, *ca.collocation_points(degree, scheme)])
    n = degree + 1
    C = np.zeros((n, n))
    D = np.zeros(n)
    for j in range(n):
        p = np.poly1d([1.0])
        for r in range(n):
            if r != j:
                p *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
        D[j] = p(1.0)
        dp = np.polyder(p)
        C[j] = [dp(t) for t in tau]
    return C, D, tau


@dataclass(frozen=True)
class Solution:
    """What IPOPT returned for one start: status, effort, trajectories at the boundaries, timing."""

    status: str
    iterations: int
    effort: float  # N^2 m^2 s
    t: Array  # (N+1,)
    x: Array  # (N+1, 6)
    u: Array  # (N+1, 2)
    w: Array  # the whole decision vector, for warm starts
    seconds: float

    @property
    def succeeded(self) -> bool:
        """IPOPT converged to a (locally optimal) feasible point."""
        return self.status in SUCCESS


class Transcription:
    """The NLP of :mod:`this module <orthosis_cli.savable.transcription>` for one model and config.

    Building it takes about a second; one instance solves every start of a chunk (the initial state
    is a parameter).  ``mesh`` replaces the config's interval boundaries (a refined mesh,
    :mod:`orthosis_cli.savable.refine`).
    """

    def __init__(self, model: Model, cfg: SavableConfig, mesh: Array | None = None) -> None:
        self.model = model
        self.cfg = cfg
        col = cfg.collocation
        self.t = cfg.mesh if mesh is None else np.asarray(mesh, dtype=float)
        n, d = self.t.size - 1, col.degree
        self.n, self.d = n, d
        h = ca.DM(np.diff(self.t)).T  # (1, n): each interval's length
        C, D, tau = _collocation_matrices(d, col.scheme)
        self._tau = tau
        F = dynamics_function(model, Plant(model, cfg.plant))
        X = ca.MX.sym("X", 6, n + 1)
        Xc = ca.MX.sym("Xc", 6, n * d)
        U = ca.MX.sym("U", 2, n + 1)
        x0 = ca.MX.sym("x0", 6)
        margin = ca.MX.sym("margin", 3)  # knee (rad), ZMP (m), final band (rad)
        # torques at the collocation points, interpolated linearly in each interval
        Uc = ca.horzcat(*[(1 - tau[j]) * U[:, :n] + tau[j] * U[:, 1:] for j in range(1, d + 1)])
        # reorder so that column k*d + (j-1) is point j of interval k, as Xc is laid out
        order = np.arange(n * d).reshape(d, n).T.ravel()
        Uc = Uc[:, order.tolist()]
        fc, pc = F.map(n * d)(Xc, Uc, margin[0], margin[1])
        _, pn = F.map(n + 1)(X, U, margin[0], margin[1])
        g: list[Any] = [X[:, 0] - x0]
        lbg: list[Array] = [np.zeros(6)]
        ubg: list[Array] = [np.zeros(6)]
        start = X[:, :n]
        for j in range(1, d + 1):
            slope = C[0, j] * start
            for r in range(d):
                slope = slope + C[r + 1, j] * Xc[:, r::d]
            g.append(ca.vec(ca.repmat(h, 6, 1) * fc[:, j - 1 :: d] - slope))
            lbg.append(np.zeros(6 * n))
            ubg.append(np.zeros(6 * n))
        end = D[0] * start
        for r in range(d):
            end = end + D[r + 1] * Xc[:, r::d]
        g.append(ca.vec(end - X[:, 1:]))
        lbg.append(np.zeros(6 * n))
        ubg.append(np.zeros(6 * n))
        th = cfg.thresholds
        lo = np.array([-np.inf, 0.0, -np.inf, 0.0])
        hi = np.array([math.radians(th.hyperextension_deg), np.inf, 0.0, np.inf])
        g.append(ca.vec(pc))
        lbg.append(np.tile(lo, n * d))
        ubg.append(np.tile(hi, n * d))
        g.append(ca.vec(pn))
        lbg.append(np.tile(lo, n + 1))
        ubg.append(np.tile(hi, n + 1))
        band = math.radians(th.settle_band_deg)
        g.append(X[:3, -1] - Q0 + margin[2])
        g.append(X[:3, -1] - Q0 - margin[2])
        lbg += [np.full(3, -np.inf), np.full(3, -band)]
        ubg += [np.full(3, band), np.full(3, np.inf)]
        # exact integral of the squared linear torques over each interval
        a, b = U[:, :n], U[:, 1:]
        effort = ca.sum2(h * ca.sum1(a * a + a * b + b * b)) / 3.0
        w = ca.veccat(X, Xc, U)
        s = cfg.solver
        opts: dict[str, Any] = {
            "expand": True,
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": s.max_iter,
            "ipopt.tol": s.tol,
            "ipopt.constr_viol_tol": s.constraint_tol,
        }
        nlp: dict[str, Any] = {"x": w, "p": ca.vertcat(x0, margin), "f": effort, "g": ca.vertcat(*g)}
        self._solver = ca.nlpsol("savable", "ipopt", nlp, opts)
        self._nlp, self._opts = nlp, opts
        #: solvers of the same problem with another iteration limit, built when first asked for
        self._capped: dict[int, Any] = {}
        self._lbg = np.concatenate(lbg)
        self._ubg = np.concatenate(ubg)
        self._nx, self._nxc, self._nu = 6 * (n + 1), 6 * n * d, 2 * (n + 1)
        lim = cfg.torque_limit_nm
        # the states' bounds: the knee's and hip's speeds (rows 4, 5 of X and Xc, column-major in w)
        speed = np.full((self._nx + self._nxc) // 6 * 6, np.inf).reshape(-1, 6)
        if cfg.speed_limit_deg_s is not None:
            speed[:, 4:] = math.radians(cfg.speed_limit_deg_s)
        self._lbw = np.concatenate([-speed.ravel(), np.full(self._nu, -lim)])
        self._ubw = np.concatenate([speed.ravel(), np.full(self._nu, lim)])

    def guess(self, x0: Array) -> Array:
        """The cold start: the state moving linearly to upright over the first 40 % of the horizon, no torque.

        Parameters
        ----------
        x0 : ndarray
            The initial state (6,).
        """
        s = np.minimum(1.0, self.t / (0.4 * self.t[-1]))
        up = np.concatenate([Q0, np.zeros(3)])
        xg = (1.0 - s)[None, :] * x0[:, None] + s[None, :] * up[:, None]
        xcg = np.repeat(xg[:, : self.n], self.d, axis=1)
        return np.concatenate([xg.ravel(order="F"), xcg.ravel(order="F"), np.zeros(self._nu)])

    def guess_from(self, t: Array, x: Array, u: Array) -> Array:
        """A warm start from a trajectory of another mesh (a savable map's cell): sampled at this mesh's boundaries.

        Beyond the trajectory's end its last state and torque are held; the collocation points take their
        interval's starting state, as in :meth:`guess`.

        Parameters
        ----------
        t : ndarray
            The trajectory's times, s (rising).
        x : ndarray
            Its states (len(t), 6).
        u : ndarray
            Its torques (len(t), 2).
        """
        xs = np.stack([np.interp(self.t, t, x[:, j]) for j in range(6)])  # (6, n + 1)
        us = np.stack([np.interp(self.t, t, u[:, j]) for j in range(2)], axis=1)  # (n + 1, 2)
        xcg = np.repeat(xs[:, : self.n], self.d, axis=1)
        return np.concatenate([xs.ravel(order="F"), xcg.ravel(order="F"), us.ravel()])

    def collocation_times(self) -> Array:
        """The times of the collocation points, s, laid out as the decision vector holds them (n * d,)."""
        h = np.diff(self.t)
        return (self.t[:-1, None] + h[:, None] * self._tau[None, 1:]).ravel()

    def guess_refined(self, coarse: Transcription, sol: Solution) -> Array:
        """A warm start from ``sol``, a solution of ``coarse`` whose mesh this one refines.

        The states at this mesh's boundaries and collocation points are ``coarse``'s polynomials there
        (:meth:`states`), and the torques its linear ones: the coarse solution itself, written on the finer
        mesh, so IPOPT starts next to it.

        Parameters
        ----------
        coarse : Transcription
            The transcription ``sol`` solves.
        sol : Solution
            Its solution.
        """
        xs = coarse.states(sol, self.t)  # (n + 1, 6)
        xc = coarse.states(sol, self.collocation_times())  # (n * d, 6)
        us = np.stack([np.interp(self.t, sol.t, sol.u[:, j]) for j in range(2)], axis=1)
        return np.concatenate([xs.ravel(), xc.ravel(), us.ravel()])

    def states(self, sol: Solution, t: Array) -> Array:
        """The collocation polynomials' state at times ``t`` (s, within the horizon), shape (len(t), 6).

        In each interval the state is the degree-``d`` Lagrange polynomial through the interval's start
        and its collocation points (the decision variables), so between the boundaries this is the
        solution itself, not an interpolation of its boundary states.

        Parameters
        ----------
        sol : Solution
            A solution of this transcription (its decision vector ``w``).
        t : ndarray
            Times, s, in ``[0, duration_s]``.
        """
        ta = np.asarray(t, dtype=float)
        n, d = self.n, self.d
        X = sol.w[: self._nx].reshape(n + 1, 6)
        Xc = sol.w[self._nx : self._nx + self._nxc].reshape(n * d, 6)
        k = np.clip(np.searchsorted(self.t, ta, side="right") - 1, 0, n - 1)
        s = (ta - self.t[k]) / (self.t[k + 1] - self.t[k])
        tau = self._tau
        out = np.zeros((ta.size, 6))
        for j in range(d + 1):
            basis = np.ones_like(s)
            for r in range(d + 1):
                if r != j:
                    basis = basis * (s - tau[r]) / (tau[j] - tau[r])
            pts = X[k] if j == 0 else Xc[k * d + j - 1]
            out += basis[:, None] * pts
        return out

    def solve(
        self,
        x0: Array,
        w0: Array | None = None,
        *,
        backoff: bool = True,
        margins: Margins | None = None,
        max_iter: int | None = None,
    ) -> Solution:
        """Solve the problem of one start, from ``w0`` (a neighbour's solution) or the cold start.

        Parameters
        ----------
        x0 : ndarray
            The initial state (6,), at rest and balanced.
        w0 : ndarray, optional
            Initial guess for the decision vector; :meth:`guess` when omitted.
        backoff : bool
            Tighten the knee, ZMP and final-band constraints by ``solver.backoff_*`` (the solution
            then rides a margin that the replay's finer sampling can rely on); without it the
            constraints are exactly the thresholds.
        margins : Margins, optional
            Explicit back-offs, torque included (``backoff`` is then not used); the torque bound
            becomes ``torque_limit_nm - margins.torque_nm``.
        max_iter : int, optional
            IPOPT's iteration limit for this solve (the config's ``solver.max_iter`` when omitted); the
            solves within it are the same iterations as under the config's limit.
        """
        b = self.cfg.solver
        solver = self._solver
        if max_iter is not None and max_iter != b.max_iter:
            if max_iter not in self._capped:
                opts = {**self._opts, "ipopt.max_iter": int(max_iter)}
                self._capped[max_iter] = ca.nlpsol("savable", "ipopt", self._nlp, opts)
            solver = self._capped[max_iter]
        if margins is None:
            margins = (
                Margins(math.radians(b.backoff_knee_deg), b.backoff_zmp_m, math.radians(b.backoff_band_deg))
                if backoff
                else Margins()
            )
        margin = [margins.knee_rad, margins.zmp_m, margins.band_rad]
        lbw, ubw = self._lbw, self._ubw
        if margins.torque_nm:
            lbw, ubw = lbw.copy(), ubw.copy()
            lim = self.cfg.torque_limit_nm - margins.torque_nm
            lbw[-self._nu :] = -lim
            ubw[-self._nu :] = lim
        start = time.perf_counter()
        sol = solver(
            x0=self.guess(x0) if w0 is None else w0,
            p=np.concatenate([x0, margin]),
            lbx=lbw,
            ubx=ubw,
            lbg=self._lbg,
            ubg=self._ubg,
        )
        st = solver.stats()
        w = np.asarray(sol["x"], dtype=float).ravel()
        x = w[: self._nx].reshape(self.n + 1, 6)
        u = w[self._nx + self._nxc :].reshape(self.n + 1, 2)
        return Solution(
            status=str(st.get("return_status", "other")),
            iterations=int(st.get("iter_count", 0)),
            effort=float(sol["f"]),
            t=self.t,
            x=x,
            u=u,
            w=w,
            seconds=time.perf_counter() - start,
        )
