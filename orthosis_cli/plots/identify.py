"""Figures in the style of the paper's Fig. 4 (ankle), Fig. 5 (shank) and Fig. 7 (thigh-torso).

matplotlib is imported lazily (the ``plot`` extra); the identify commands call
these only with ``--plot``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from orthosis_cli.identify.ankle import NAMES, model_moment
from orthosis_cli.plots import pyplot, save


def ankle_figure(res: Any, path: Path, overwrite: bool = False) -> None:
    """Fig. 4: applied moment against angular displacement, with the fitted Eq. 8.

    Parameters
    ----------
    res : AnkleResult
        What :func:`orthosis_cli.identify.ankle.identify` returns.
    path : Path
        The figure to write (format by suffix).
    overwrite : bool
        Replace an existing file.
    """

    plt = pyplot()
    d = res.data
    x = np.array([getattr(res.params, n) for n in NAMES])
    th = np.linspace(d.angle.min(), d.angle.max(), 400)
    fig, ax = plt.subplots(figsize=(6, 4))
    for sgn, label, marker in ((1, "dorsiflexion sweep", "o"), (-1, "plantarflexion sweep", "s")):
        sel = d.direction == sgn
        ax.plot(d.angle[sel], d.moment[sel], marker, ms=4, mfc="none", label=label)
    ax.plot(th, model_moment(x, th), "k-", label=f"Eq. 8 fit (RMS {res.params.rms_nm:.3f} Nm)")
    ax.set_xlabel("ankle angle θ (rad)")
    ax.set_ylabel("applied moment (Nm)")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, path, overwrite=overwrite, dpi=130, bbox_inches="tight")


def shank_figure(res: Any, path: Path, overwrite: bool = False) -> None:
    """Fig. 5: the release responses and the moment predicted by Eq. 9 against the ankle-model input.

    Parameters
    ----------
    res : ShankResult
        What :func:`orthosis_cli.identify.shank.identify` returns.
    path : Path
        The figure to write (format by suffix).
    overwrite : bool
        Replace an existing file.
    """
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for k in np.unique(res.trial):
        sel = res.trial == k
        t = res.t[sel] - res.t[sel][0]
        axes[0].plot(t, res.q1[sel] - np.pi / 2, lw=1, label=f"trial {k}")
        axes[1].plot(t, res.u1[sel], lw=1, label=f"ankle model, trial {k}")
        axes[1].plot(t, res.u1_fit[sel], "--", lw=1, label=f"Eq. 9, trial {k}")
    axes[0].set_ylabel("q1 - π/2 (rad)")
    axes[1].set_ylabel("u1 (Nm)")
    axes[1].set_xlabel("time after trim (s)")
    axes[1].set_title(f"RMS {res.params.rms_nm:.4f} Nm, q_r - π/2 = {res.threshold_rad:.4g} rad", fontsize=9)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    save(fig, path, overwrite=overwrite, dpi=130, bbox_inches="tight")


def thigh_torso_figure(res: Any, path: Path, overwrite: bool = False) -> None:
    """Fig. 7: applied torques, joint angles, and the torques predicted by Eq. 10.

    Parameters
    ----------
    res : ThighTorsoResult
        What :func:`orthosis_cli.identify.thigh_torso.identify` returns.
    path : Path
        The figure to write (format by suffix).
    overwrite : bool
        Replace an existing file.
    """
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    rms = res.params.rms_nm or [0.0, 0.0]
    for j, name in enumerate(("knee", "hip")):
        axes[j].plot(res.t, res.u[:, j], lw=0.5, label=f"{name} torque, measured")
        axes[j].plot(res.t, res.u_fit[:, j], lw=0.5, label=f"Eq. 10 (RMS {rms[j]:.3f} Nm)")
        axes[j].set_ylabel(f"{name} torque (Nm)")
        axes[j].legend(fontsize=7)
        axes[j].grid(alpha=0.3)
    axes[2].plot(res.t, res.q[:, 0], lw=0.8, label="thigh q1")
    axes[2].plot(res.t, res.q[:, 1], lw=0.8, label="hip q2")
    axes[2].set_ylabel("angle (rad)")
    axes[2].set_xlabel("time (s)")
    axes[2].legend(fontsize=7)
    axes[2].grid(alpha=0.3)
    save(fig, path, overwrite=overwrite, dpi=130, bbox_inches="tight")
