"""Figs. 13-14 of a rig run (joint angles, torques and ZMP against time) and the rig's datasets (Figs. 4, 5, 7)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from orthosis_cli.artefacts import DATASET_KIND, RIG_RUN_KIND, open_h5
from orthosis_cli.model import Model
from orthosis_cli.model.plant import Plant, PlantOptions
from orthosis_cli.plots import pyplot, save


def plot_run(run: str | Path, model: Model, out: str | Path) -> Path:
    """Draw the left leg as the host saw it (solid) and the device's truth (dashed) to ``out``.

    The host's ZMP is computed from the model's accelerations under the commanded torques; the truth is drawn
    only when the run recorded it.

    Parameters
    ----------
    run : str or Path
        A rig run (``orthosis/rig-run``).
    model : Model
        The host's model: its ZMP and support region.
    out : str or Path
        The figure to write.
    """
    plt = pyplot()
    with open_h5(run, RIG_RUN_KIND) as fh:
        t = np.asarray(fh["host/t_s"])
        q = np.asarray(fh["host/q"])[:, 0]
        qd = np.asarray(fh["host/qd"])[:, 0]
        u = np.asarray(fh["host/u_cmd"])[:, 0]
        truth = None
        if "truth/q" in fh:
            tick = np.asarray(fh["host/tick"])
            ttick = np.asarray(fh["truth/tick"])
            sel = np.isin(ttick, tick)
            truth = (
                (ttick[sel] - tick[0]) * float(fh.attrs["period_s"]),
                np.asarray(fh["truth/q"])[sel][:, 0],
                np.asarray(fh["truth/u_applied"])[sel][:, 0],
                np.asarray(fh["truth/zmp_m"])[sel][:, 0],
            )
    zmp = model.zmp(q, qd, Plant(model, PlantOptions()).accel(q, qd, u))
    a = model.params.assumptions
    fig, ax = plt.subplots(3, 1, figsize=(6.5, 7.5), sharex=True)
    dev = np.degrees(q - np.array([math.pi / 2, 0.0, 0.0]))
    for j, (name, c) in enumerate((("ankle", "C0"), ("knee", "C1"), ("hip", "C2"))):
        ax[0].plot(t, dev[:, j], color=c, label=name)
        if truth is not None:
            ax[0].plot(truth[0], np.degrees(truth[1][:, j] - (math.pi / 2 if j == 0 else 0.0)), "--", color=c, lw=0.8)
    ax[0].set_ylabel("joint angle (deg)")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].plot(t, u[:, 0], color="C1", label="knee")
    ax[1].plot(t, u[:, 1], color="C2", label="hip")
    if truth is not None:
        ax[1].plot(truth[0], truth[2][:, 0], "--", color="C1", lw=0.8)
        ax[1].plot(truth[0], truth[2][:, 1], "--", color="C2", lw=0.8)
    ax[1].set_ylabel("torque (Nm)")
    ax[1].legend(loc="upper right", fontsize=8)
    ax[2].plot(t, 1000 * zmp, color="k", label="ZMP (model accelerations)")
    if truth is not None:
        ax[2].plot(truth[0], 1000 * truth[3], "--", color="0.5", lw=0.8, label="ZMP (truth)")
    for y in (a.support_heel_m, a.support_toe_m):
        ax[2].axhline(1000 * y, color="r", lw=0.8, ls=":")
    ax[2].set_ylabel("ZMP (mm)")
    ax[2].set_xlabel("time (s)")
    ax[2].legend(loc="upper right", fontsize=8)
    fig.suptitle("rig run: host view (solid), device truth (dashed)", fontsize=10)
    fig.tight_layout()
    return save(fig, out)


def plot_dataset(path: str | Path, out: str | Path) -> Path:
    """Fig. 4 / 5 / 7-style view of an identification dataset written by the rig.

    Parameters
    ----------
    path : str or Path
        The dataset (``orthosis/dataset``): ankle-load, shank-release or thigh-torso-excitation.
    out : str or Path
        The figure to write.
    """
    plt = pyplot()
    with open_h5(path, DATASET_KIND) as fh:
        exp = str(fh.attrs["experiment"])
        if exp == "ankle-load":
            fig, ax = plt.subplots(figsize=(5.5, 4))
            d = np.asarray(fh["direction"])
            for sign, label in ((1, "dorsiflexion sweep"), (-1, "plantarflexion sweep")):
                sel = d == sign
                ax.plot(np.asarray(fh["angle_rad"])[sel], np.asarray(fh["moment_nm"])[sel], "o", label=label)
            ax.set_xlabel("IMU angle theta (rad)")
            ax.set_ylabel("applied ankle moment (Nm)")
            ax.legend(fontsize=8)
        elif exp == "shank-release":
            fig, ax = plt.subplots(figsize=(6.5, 4))
            for k in sorted(fh["trials"]):
                g = fh["trials"][k]
                ax.plot(
                    np.asarray(g["t_s"]),
                    np.asarray(g["angle_rad"]),
                    label=f"trial {k} ({int(g.attrs['direction']):+d})",
                )
                ax.axvline(float(g.attrs["release_time_s"]), color="0.6", lw=0.8, ls=":")
            ax.set_xlabel("time (s)")
            ax.set_ylabel("IMU angle theta (rad)")
            ax.legend(fontsize=8)
        else:
            fig, axs = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
            t = np.asarray(fh["t_s"])
            q = np.asarray(fh["q_rad"])
            u = np.asarray(fh["u_nm"])
            axs[0].plot(t, u[:, 0], label="knee")
            axs[0].plot(t, u[:, 1], label="hip")
            axs[0].set_ylabel("applied torque (Nm)")
            axs[0].legend(fontsize=8)
            axs[1].plot(t, np.degrees(q[:, 0]), label="thigh from horizontal")
            axs[1].plot(t, np.degrees(q[:, 1]), label="hip")
            axs[1].set_ylabel("angle (deg)")
            axs[1].set_xlabel("time (s)")
            axs[1].legend(fontsize=8)
    fig.suptitle(f"rig dataset: {exp}", fontsize=10)
    fig.tight_layout()
    return save(fig, out)
