r"""The MPC's optimal-control problem and one real-time iteration of it (Gauss-Newton SQP, HPIPM).

The horizon is :math:`N` intervals of :math:`\Delta`; the unknowns are the states at the nodes and a
torque held over each interval, ordered :math:`[x_0, u_0, x_1, u_1, \dots, x_N]` (the stage order
HPIPM reads).  The constraints, stage by stage:

* the gap :math:`\phi(x_k, u_k) - x_{k+1} = 0`, with :math:`\phi` fixed-step RK4 (``substeps`` per
  interval) of :math:`\dot x = [\dot q, \mathrm{Plant.accel}(q, \dot q, u)]`;
* the path of ``savable`` at :math:`(x_k, u_k)`: the knee below the hyperextension threshold less a
  margin, the ZMP inside the support region less a margin, the vertical reaction non-negative
  (:func:`~orthosis_cli.model.symbolic.dynamics_function`, the same ``Plant.accel``);
* :math:`|u_k| \le u_{max}`, and :math:`x_0` the measured state.

The path constraints are soft: each row has a slack :math:`s \ge 0` (a stage's controls are the two
torques and the four slacks) that costs :math:`l_1 s + l_2 s^2`.  With them hard, the QP failed at most
periods of the Sect. 4.1 crouch once the margins were added.

The cost is :math:`\sum_k \Delta\,(\|x_k - x_{up}\|_Q^2 + \|u_k\|_R^2) + \|x_N - x_{up}\|_P^2`, with
:math:`P` the upright LQR's cost-to-go.  It is quadratic, so the Gauss-Newton Hessian (the constraints'
curvature left out) is the cost's own and constant; one iteration linearises the constraints at the
current guess (one call of a compiled function) and solves the QP of the step.  A period's guess is
the previous solution, shifted by one interval when the horizon has moved on by one.

Measured (``benchmarks/bench_mpc_rti.py``, docs/mpc.md): a period's step takes a median of 1.8 ms with
HPIPM on the stage-structured QP and 30 ms with the dense daqp; the linearisation alone is about 12x
faster compiled to C than in CasADi's virtual machine (0.2 against 2.5 ms).  HPIPM needs finite
bounds (``qp_inf``): at CasADi's default of 1e8 it did not converge.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from orthosis_cli.control.linearize import linear_plant
from orthosis_cli.control.lqr import lqr_gain, open_loop
from orthosis_cli.errors import ConfigError
from orthosis_cli.model import Model
from orthosis_cli.model.model import Q0
from orthosis_cli.model.plant import Plant, PlantOptions
from orthosis_cli.model.symbolic import dynamics_function

Array = NDArray[Any]

#: upright at rest: the state the MPC regulates to (tracking.py's is not importable here: it imports controllers)
X_UPRIGHT = np.concatenate([Q0, np.zeros(3)])

NX, NT, NG = 6, 2, 4
#: a stage's controls: the two torques, then a slack for each path constraint
NU = NT + NG
#: how each slack relaxes its path row: the knee (<=), the heel (>=), the toe (<=), the reaction (>=)
SLACK_SIGN = np.array([-1.0, 1.0, -1.0, 1.0])


@dataclass(frozen=True)
class Problem:
    """What the OCP is made of (the controller's parameters, in SI units)."""

    intervals: int
    interval_s: float
    substeps: int
    torque_limit_nm: float
    hyperextension_rad: float
    knee_margin_rad: float
    zmp_margin_m: float
    Q: Array
    R: Array
    terminal_friction_mode: str
    plant: PlantOptions
    slack_l1: float = 1.0e3
    slack_l2: float = 1.0e5
    qp: str = "hpipm"
    qp_inf: float = 1e4
    qp_max_iter: int = 100
    compile: bool = True


@dataclass(frozen=True)
class Step:
    """One real-time iteration: the new guess, whether its QP succeeded, the QP's iterations, the wall time."""

    z: Array
    ok: bool
    iterations: int
    seconds: float


def cache_dir() -> Path:
    """Where compiled functions are kept: ``$ORTHOSIS_CACHE_DIR``, else ``$XDG_CACHE_HOME/orthosis-cli`` (~/.cache)."""
    env = os.environ.get("ORTHOSIS_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "orthosis-cli"


def compiled(fn: Any, what: str) -> Any:
    """``fn`` generated as C, compiled once (``$CC``, else ``cc``; -O1) and loaded; cached by the source's digest.

    The digest covers the generated source, so a changed model or horizon is a new file and an unchanged
    one is loaded without compiling.  The shared object is written under a temporary name and renamed.

    Parameters
    ----------
    fn : casadi.Function
        The function.
    what : str
        The config key that turns compilation off, named in the error when there is no compiler.
    """
    compiler = os.environ.get("CC") or "cc"
    with tempfile.TemporaryDirectory(prefix="orthosis-cg-") as tmp:
        cg = ca.CodeGenerator(f"{fn.name()}.c")
        cg.add(fn)
        cg.generate(tmp + os.sep)
        src = Path(tmp) / f"{fn.name()}.c"
        code = src.read_bytes()
        flags = ["-O1", "-fPIC", "-shared"]
        digest = hashlib.sha256(code + " ".join([compiler, *flags]).encode()).hexdigest()[:24]
        target = cache_dir() / f"{fn.name()}-{digest}.so"
        if not target.exists():
            if shutil.which(compiler) is None:
                raise ConfigError(
                    f"{what}: no C compiler ({compiler!r}) to compile the MPC's linearisation; set {what}: false"
                )
            target.parent.mkdir(parents=True, exist_ok=True)
            part = target.with_name(f".{target.name}.{os.getpid()}")
            run = subprocess.run([compiler, *flags, str(src), "-o", str(part), "-lm"], capture_output=True, text=True)
            if run.returncode != 0:
                part.unlink(missing_ok=True)
                raise ConfigError(f"{what}: {compiler} failed on the generated code: {run.stderr.strip()[:200]}")
            os.replace(part, target)
    return ca.external(fn.name(), str(target))


class RTI:
    """The OCP of a :class:`Problem` for one model, and its real-time iteration.

    Parameters
    ----------
    model : Model
        The prediction model's model.
    problem : Problem
        Horizon, limits, weights, plant options and solver.
    """

    def __init__(self, model: Model, problem: Problem) -> None:
        self.problem = p = problem
        n = p.intervals
        self.n, self.nz = n, (NX + NU) * n + NX
        F = dynamics_function(model, Plant(model, p.plant))
        x, u, sl = ca.SX.sym("x", NX), ca.SX.sym("u", NT), ca.SX.sym("s", NG)
        xdot, path = F(x, u, p.knee_margin_rad, p.zmp_margin_m)
        #: the prediction model's ``xdot(x, u)``
        self.xdot = ca.Function("mpc_xdot", [x, u], [xdot])
        hs = ca.SX.sym("h")
        k1 = self.xdot(x, u)
        k2 = self.xdot(x + hs / 2 * k1, u)
        k3 = self.xdot(x + hs / 2 * k2, u)
        k4 = self.xdot(x + hs * k3, u)
        #: one RK4 step of the prediction model, ``advance(x, u, h)``: the OCP's substep, and what an
        #: asynchronous law predicts its next re-plan's state with
        self.advance = ca.Function("mpc_advance", [x, u, hs], [x + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
        path = path + ca.DM(SLACK_SIGN) * sl
        h, xn = p.interval_s / p.substeps, x
        for _ in range(p.substeps):
            xn = self.advance(xn, u, h)
        w = ca.vertcat(x, u, sl)
        stage = ca.Function(
            "mpc_stage", [x, ca.vertcat(u, sl)], [xn, ca.jacobian(xn, w), path, ca.jacobian(path, w)]
        ).expand()
        self.lin = self._linearisation(stage)
        if p.compile:
            self.lin = compiled(self.lin, "mpc.solver.compile")
        A, B = open_loop(linear_plant(model, p.terminal_friction_mode, foot=p.plant.ankle_stiffness))
        self.K_upright, P = lqr_gain(A, B, p.Q, p.R)
        H = np.zeros((self.nz, self.nz))
        ref = np.zeros(self.nz)
        for k in range(n):
            i = (NX + NU) * k
            H[i : i + NX, i : i + NX] = p.Q * p.interval_s
            H[i + NX : i + NX + NT, i + NX : i + NX + NT] = p.R * p.interval_s
            H[i + NX + NT : i + NX + NU, i + NX + NT : i + NX + NU] = np.eye(NG) * p.slack_l2
            ref[i : i + NX] = X_UPRIGHT
        H[-NX:, -NX:] = P
        ref[-NX:] = X_UPRIGHT
        self.H, self.H_np, self.ref = ca.DM(ca.sparsify(ca.DM(H))), H, ref
        self.c = np.zeros(self.nz)  # the slacks' linear (exact) penalty
        for k in range(n):
            i = (NX + NU) * k + NX + NT
            self.c[i : i + NG] = p.slack_l1
        lo = np.array([-np.inf, 0.0, -np.inf, 0.0])
        hi = np.array([p.hyperextension_rad, np.inf, 0.0, np.inf])
        self.lbg = np.tile(np.concatenate([np.zeros(NX), lo]), n)
        self.ubg = np.tile(np.concatenate([np.zeros(NX), hi]), n)
        self.lbz, self.ubz = np.full(self.nz, -np.inf), np.full(self.nz, np.inf)
        for k in range(n):
            i = (NX + NU) * k + NX
            self.lbz[i : i + NT], self.ubz[i : i + NT] = -p.torque_limit_nm, p.torque_limit_nm
            self.lbz[i + NT : i + NU] = 0.0
        opts: dict[str, Any] = {"error_on_fail": False}
        if p.qp == "hpipm":
            opts.update({
                "N": n, "nx": [NX] * (n + 1), "nu": [NU] * n + [0], "ng": [NG] * n + [0], "inf": p.qp_inf,
                "hpipm": {"iter_max": p.qp_max_iter},
            })  # fmt: skip
        elif p.qp == "qrqp":
            opts.update({"print_iter": False, "print_header": False, "print_info": False, "max_iter": p.qp_max_iter})
        self.qp = ca.conic("mpc_qp", p.qp, {"h": self.H.sparsity(), "a": self.lin.sparsity_out(1)}, opts)

    def _linearisation(self, stage: Any) -> Any:
        """``lin(z) -> (g, dg/dz)``: the constraints and their Jacobian at the guess ``z``."""
        n, nz, s = self.n, self.nz, NX + NU
        z = ca.MX.sym("z", nz)
        X = ca.horzcat(*[z[s * k : s * k + NX] for k in range(n)])
        U = ca.horzcat(*[z[s * k + NX : s * k + s] for k in range(n)])
        xn, Jf, pk, Jp = stage.map(n)(X, U)
        rows, g = [], []
        for k in range(n):
            left, right = s * k, nz - s * k - s
            rows.append(
                ca.horzcat(ca.MX(NX, left), Jf[:, s * k : s * k + s], -ca.MX(ca.DM.eye(NX)), ca.MX(NX, right - NX))
            )
            rows.append(ca.horzcat(ca.MX(NG, left), Jp[:, s * k : s * k + s], ca.MX(NG, right)))
            g += [xn[:, k] - z[s * (k + 1) : s * (k + 1) + NX], pk[:, k]]
        return ca.Function("mpc_lin", [z], [ca.vertcat(*g), ca.vertcat(*rows)])

    def initial(self, x: Array) -> Array:
        """The first guess from state ``x``: every node at ``x``, no torque.

        Parameters
        ----------
        x : ndarray
            The measured state (6,).
        """
        z = np.zeros(self.nz)
        for k in range(self.n + 1):
            z[(NX + NU) * k : (NX + NU) * k + NX] = x
        return z

    def shift(self, z: Array) -> Array:
        """The guess one interval on: each stage takes the next one's values; the last is repeated.

        Parameters
        ----------
        z : ndarray
            The current guess.
        """
        s = NX + NU
        return np.concatenate([z[s:], z[-NX - NU : -NX], z[-NX:]])

    def step(self, z: Array, x: Array) -> Step:
        """One Gauss-Newton SQP step from guess ``z`` with the first node at the measured ``x``.

        Parameters
        ----------
        z : ndarray
            The guess.
        x : ndarray
            The measured state (6,).
        """
        t0 = time.perf_counter()
        g, A = self.lin(z)
        g = np.asarray(g).ravel()
        grad = self.H_np @ (z - self.ref) + self.c
        lbx, ubx = self.lbz - z, self.ubz - z
        lbx[:NX] = ubx[:NX] = x - z[:NX]
        r = self.qp(h=self.H, g=grad, a=A, lba=self.lbg - g, uba=self.ubg - g, lbx=lbx, ubx=ubx)
        dz = np.asarray(r["x"]).ravel()
        stats = self.qp.stats()
        ok = bool(stats.get("success", False)) and bool(np.all(np.isfinite(dz)))
        seconds = time.perf_counter() - t0
        return Step(z + dz if ok else z, ok, int(stats.get("iter_count", -1)), seconds)

    def first_torque(self, z: Array) -> Array:
        """The torques of the first interval of guess ``z`` (2,).

        Parameters
        ----------
        z : ndarray
            A guess.
        """
        return np.asarray(z[NX : NX + NT], dtype=float).copy()
