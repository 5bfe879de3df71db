"""The check of a savable solution: its torques re-run on the compiled plant at a fine step.

Each collocation interval is re-run open-loop from the collocation's own state at its start, with the
linear torque held at each step's midpoint, by the RK4 of the compiled kernel at ``replay.dt_s``
(the integrator ``viability`` uses).  A solution passes when, at every fine step, the knee stays
below the hyperextension threshold, the ZMP in the support region and the knee's and hip's speeds
within the speed limit (within the stated tolerances), each interval ends where the collocation
says it does (``replay.defect_deg``), and the final state is in the settling band.

Why interval by interval, and not one open-loop run over the whole horizon: the upright pendulum
is unstable, so a whole-horizon open-loop replay amplifies the 1e-9 differences between two
correct integrators by :math:`e^{\\lambda T}` and leaves any tolerance within a second or two,
whatever the collocation's quality.  That time is still measured and stored
(``open_loop_divergence_s``), so the claim can be checked on any map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.model import Model
from orthosis_cli.model.plant import Plant
from orthosis_cli.savable.config import SavableConfig
from orthosis_cli.savable.transcription import Q0, Solution
from orthosis_cli.sim import kernel

Array = NDArray[Any]

_ZMP = 6  # column of eval_held's output


@dataclass(frozen=True)
class ReplayResult:
    """The replay's worst figures, against the config's tolerances."""

    passed: bool
    max_defect_deg: float  # interval ends' joint angles vs the collocation's, deg
    max_speed_defect_deg_s: float  # the same for the joint speeds, deg/s
    max_knee_deg: float  # the largest knee angle (positive: extension)
    zmp_min_m: float
    zmp_max_m: float
    #: the knee's and hip's largest speed, deg/s
    max_speed_deg_s: float
    final_error_deg: float  # the largest joint's distance from upright at the end
    open_loop_divergence_s: float  # when one whole-horizon open-loop run leaves defect_deg (inf: never)
    #: the intervals (indices into the mesh) that end further from the collocation than the tolerances, or in
    #: which the knee or the ZMP crosses its threshold: where a refined mesh would help (:mod:`.refine`)
    bad_intervals: tuple[int, ...] = ()


def replay(model: Model, cfg: SavableConfig, sol: Solution) -> ReplayResult:
    """Re-run ``sol`` interval by interval on the compiled plant and check it.

    Parameters
    ----------
    model : Model
        The model the solution was computed for.
    cfg : SavableConfig
        Plant options, thresholds and the replay's step and tolerances.
    sol : Solution
        The collocation's solution (boundary states and torques).
    """
    p = kernel.pack_plant(Plant(model, cfg.plant))
    P = np.repeat(p[None, :], 2, axis=0)
    lengths = np.diff(sol.t)
    # the solution's own mesh (a refined one differs from the config's): no step longer than replay.dt_s
    steps = np.maximum(1, np.ceil(lengths / cfg.replay.dt_s - 1e-9)).astype(int)
    a = model.params.assumptions
    th = cfg.thresholds
    tol = cfg.replay
    knee_lim = math.radians(th.hyperextension_deg + tol.angle_tol_deg)
    heel, toe = a.support_heel_m - tol.zmp_tol_m, a.support_toe_m + tol.zmp_tol_m
    w_lim = math.inf if cfg.speed_limit_deg_s is None else math.radians(cfg.speed_limit_deg_s + tol.speed_tol_deg_s)
    bad: list[int] = []
    lim = math.radians(cfg.replay.defect_deg)  # the open-loop run's angles
    # row 0 restarts from the collocation's state at each interval; row 1 runs open-loop throughout
    open_loop = sol.x[0].copy()
    diverged = math.inf
    knee = float(sol.x[:, 1].max())
    w_max = float(np.abs(sol.x[:, 4:]).max())
    zmin, zmax = math.inf, -math.inf
    defect, speed_defect = 0.0, 0.0

    def torque(k: int, s: float) -> Array:
        # the torques are linear between the boundaries: fraction s of interval k
        return (1.0 - s) * sol.u[k] + s * sol.u[k + 1]

    for k, (m, h) in enumerate(zip(steps, lengths, strict=True)):
        X = np.vstack([sol.x[k], open_loop])
        dt = float(h) / int(m)
        crossed = False
        for i in range(int(m)):
            # the ZMP of the state at the step's start with the torque at that instant: the torque of the
            # step's midpoint (held for the step) led it by half a step, and where a torque ramps 1-2 Nm a
            # millisecond on a lightly loaded foot that moved the judged ZMP 3-4 mm past the toe
            z = float(kernel.eval_held(X[:1], P[:1], torque(k, i / m)[None, :])[0, _ZMP])
            u = torque(k, (i + 0.5) / m)
            U = np.vstack([u, u])
            zmin, zmax = min(zmin, z), max(zmax, z)
            X = kernel.step_held(X, P, U, dt)
            knee = max(knee, float(X[0, 1]))
            w = float(np.abs(X[0, 4:]).max())
            w_max = max(w_max, w)
            crossed = crossed or not (heel <= z <= toe and X[0, 1] < knee_lim and w <= w_lim)
        err = np.degrees(np.abs(X[0] - sol.x[k + 1]))
        defect = max(defect, float(err[:3].max()))
        speed_defect = max(speed_defect, float(err[3:].max()))
        if crossed or err[:3].max() > tol.defect_deg or err[3:].max() > tol.speed_defect_deg_s:
            bad.append(k)
        open_loop = X[1]
        if math.isinf(diverged) and not (
            np.all(np.isfinite(open_loop)) and np.abs(open_loop[:3] - sol.x[k + 1, :3]).max() <= lim
        ):
            diverged = float(sol.t[k + 1])
    z_end = float(kernel.eval_held(sol.x[-1:], p[None, :], sol.u[-1:])[0, _ZMP])
    zmin, zmax = min(zmin, z_end), max(zmax, z_end)
    final = float(np.degrees(np.abs(sol.x[-1, :3] - Q0)).max())
    ok = (
        math.degrees(knee) < th.hyperextension_deg + tol.angle_tol_deg
        and zmin >= a.support_heel_m - tol.zmp_tol_m
        and zmax <= a.support_toe_m + tol.zmp_tol_m
        and defect <= tol.defect_deg
        and speed_defect <= tol.speed_defect_deg_s
        and w_max <= w_lim
        and final <= th.settle_band_deg + tol.angle_tol_deg
    )
    return ReplayResult(
        passed=bool(ok),
        max_defect_deg=defect,
        max_speed_defect_deg_s=speed_defect,
        max_knee_deg=math.degrees(knee),
        zmp_min_m=zmin,
        zmp_max_m=zmax,
        max_speed_deg_s=math.degrees(w_max),
        final_error_deg=final,
        open_loop_divergence_s=diverged,
        bad_intervals=tuple(bad),
    )
