"""The robustness of controllers: a bar per criterion and controller, and the robust viability map."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from orthosis_cli.plots import pyplot, save


def robustness_figure(results: dict[str, dict[str, float]], path: str | Path) -> Path:
    """Each criterion's score (and the overall one) as bars, one colour per controller.

    Parameters
    ----------
    results : dict
        ``name -> {criterion: score in [0, 1], ..., "overall": score}``.
    path : str or Path
        The figure.
    """
    plt = pyplot()
    names = list(results)
    crits: list[str] = []
    for r in results.values():
        crits += [c for c in r if c not in crits and c != "overall"]
    fig, ax = plt.subplots(figsize=(8, 4.2))
    width = 0.8 / max(1, len(names))
    x = np.arange(len(crits) + 1)
    for i, name in enumerate(names):
        r = results[name]
        vals = [100 * r.get(c, np.nan) for c in [*crits, "overall"]]
        ax.bar(x + (i - (len(names) - 1) / 2) * width, vals, width, label=name)
    ax.set_xticks(x, [*crits, "overall"], rotation=30, ha="right")
    ax.set_ylabel("score (% of successes)")
    ax.set_ylim(0, 105)
    ax.set_title("robustness of the crouch-to-stand")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save(fig, path)


def robust_map_figure(knee_deg: Any, hip_deg: Any, p_viable: Any, path: str | Path, title: str = "") -> Path:
    """P(viable) over the grid under the identified model uncertainty, as Fig. 11 with its colour.

    Parameters
    ----------
    knee_deg, hip_deg : ndarray
        The grid's axes (deg).
    p_viable : ndarray
        P(viable) per cell (hip rows, knee columns; NaN: no balanced start).
    path : str or Path
        The figure.
    title : str
        The controller's name.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 5.5))
    K, H = np.meshgrid(knee_deg, hip_deg)
    mesh = ax.pcolormesh(K, H, np.ma.masked_invalid(p_viable), shading="nearest", cmap="RdYlGn", vmin=0, vmax=1)
    fig.colorbar(mesh, ax=ax, label="P(viable) over the model draws")
    ax.set_xlabel("initial knee angle (deg, flexion negative)")
    ax.set_ylabel("initial hip angle (deg, flexion positive)")
    ax.set_title(f"robust region of viability {title}: mean {100 * float(np.nanmean(p_viable)):.0f}%")
    fig.tight_layout()
    return save(fig, path)
