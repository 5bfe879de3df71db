"""Figs. 9-12: crouch-to-stand trajectories and regions of viability.

* :func:`trajectory_figure` — Fig. 9/10: joint angles, actuator torques and the ZMP
  with the support band; optionally a second trajectory dashed (the MBC's
  linearisation, as in Fig. 9).
* :func:`viability_figure` — Fig. 11/12: the peak-torque map over knee x hip with
  markers for each failure outcome.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from orthosis_cli.plots import pyplot, save
from orthosis_cli.sim import verdict


def trajectory_figure(
    traj: Any, path: str | Path, compare: Any = None, model_name: str = "", compare_label: str = "linearised"
) -> Path:
    """Angles (deg from upright), torques (Nm) and ZMP (mm) against time.

    Parameters
    ----------
    traj : Trajectory
        The simulation (its support region is shaded).
    path : str or Path
        The figure to write.
    compare : Trajectory, optional
        A second run drawn dashed (Fig. 9: the linearised loop's).
    model_name : str
        The model's name, added to the title when it has one.
    compare_label : str
        The second run's label in the legend.
    """
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(6.5, 7.5), sharex=True)
    q0 = np.array([np.pi / 2, 0.0, 0.0])
    colours = ("tab:blue", "tab:orange", "tab:green")
    runs = [(traj, "-", "")] + ([(compare, "--", f" ({compare_label})")] if compare is not None else [])
    for tr, ls, tag in runs:
        dq = np.degrees(tr.q - q0)
        for j, name in enumerate(("ankle", "knee", "hip")):
            axes[0].plot(tr.t, dq[:, j], ls, color=colours[j], label=f"{name}{tag}")
        for j, name in ((1, "knee"), (2, "hip")):
            axes[1].plot(tr.t, tr.u[:, j], ls, color=colours[j], label=f"{name}{tag}")
        axes[2].plot(tr.t, 1e3 * tr.zmp, ls, color="k", label=f"ZMP{tag}")
    heel, toe = traj.support
    axes[2].axhspan(1e3 * heel, 1e3 * toe, color="tab:green", alpha=0.12, label="support region")
    axes[2].axhline(1e3 * heel, color="tab:green", lw=0.8)
    axes[2].axhline(1e3 * toe, color="tab:green", lw=0.8)
    axes[0].set_ylabel("angle from upright (deg)")
    axes[1].set_ylabel("actuator torque (Nm)")
    axes[2].set_ylabel("ZMP (mm, anterior +)")
    axes[2].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2, loc="best")
    vs = f" (solid) and {compare_label} (dashed)" if compare is not None and compare_label != "linearised" else ""
    axes[0].set_title(f"crouch-to-stand, {traj.controller}{vs}" + (f", {model_name}" if model_name else ""))
    fig.tight_layout()
    return save(fig, path)


#: marker, colour for each failure outcome code (viable and no-IC cells are not marked)
_MARKERS = {
    verdict.Outcome.KNEE_HYPEREXTENSION: ("x", "k", "knee hyperextension"),
    verdict.Outcome.ZMP_EXIT: ("o", "r", "ZMP exit"),
    verdict.Outcome.BOTH: ("*", "m", "both"),
    verdict.Outcome.DESTABILISED: ("s", "b", "destabilised"),
    verdict.Outcome.SPEED_LIMIT: ("^", "tab:orange", "speed limit"),
}


def viability_figure(vmap: Any, path: str | Path, title: str = "") -> Path:
    """Peak torque over the grid (x knee, y hip, deg), outcome markers on top.

    Parameters
    ----------
    vmap : ViabilityMap
        The map to draw.
    path : str or Path
        The figure to write.
    title : str
        Follows "region of viability" in the title (the controller's name).
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 5.5))
    K, H = np.meshgrid(vmap.knee_deg, vmap.hip_deg)
    peak = np.ma.masked_invalid(vmap.maps["peak_torque_nm"])
    if len(vmap.knee_deg) > 1 and len(vmap.hip_deg) > 1:
        mesh = ax.pcolormesh(K, H, peak, shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label="peak actuator torque (Nm, Eq. 26)")
    for code, (mk, col, label) in _MARKERS.items():
        sel = vmap.outcome == code
        if np.any(sel):
            ax.scatter(K[sel], H[sel], marker=mk, c=col, s=18, label=label)
    sel = vmap.outcome == verdict.NO_IC
    if np.any(sel):
        ax.scatter(K[sel], H[sel], marker=".", c="0.6", s=8, label="no balanced IC")
    ax.set_xlabel("initial knee angle (deg, flexion negative)")
    ax.set_ylabel("initial hip angle (deg, flexion positive)")
    fr = vmap.fractions
    ax.set_title(
        f"region of viability {title}: viable {100 * fr.get('viable', 0):.0f}%, "
        f"hyperext. {100 * (fr.get('knee_hyperextension', 0) + fr.get('both', 0)):.0f}%"
    )
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return save(fig, path)
