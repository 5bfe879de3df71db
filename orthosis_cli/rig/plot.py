"""Fig. 13/14-style figure of a rig run: joint angles, torque inputs and ZMP against time."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from orthosis_cli.artefacts import open_h5
from orthosis_cli.errors import ConfigError
from orthosis_cli.model import Model
from orthosis_cli.model.plant import Plant, PlantOptions


def plot_run(run: str | Path, model: Model, out: str | Path) -> Path:
    """Draw the left leg as the host saw it (solid) and the device's truth (dashed) to ``out``."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ModuleNotFoundError:
        raise ConfigError("--plot needs matplotlib: pip install 'orthosis-cli[plot]'") from None
    with open_h5(run, "orthosis/rig-run") as fh:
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
    out = Path(out)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
