"""The Pareto front of a viability design: the share of starts that count against the torque they need."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from orthosis_cli.plots import pyplot, save


def pareto_figure(result: Any, path: str | Path, reference: dict[str, tuple[float, float]] | None = None) -> Path:
    """Counted fraction of the design grid against the torque limit, one point per design.

    Parameters
    ----------
    result : DesignResult
        The design (its ``pareto`` points).
    path : str or Path
        The figure.
    reference : dict, optional
        Other controllers to mark, ``name -> (peak torque Nm, fraction)`` (e.g. the paper's gains).
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    pts = sorted(result.pareto, key=lambda d: d["torque_limit_nm"])
    ax.plot(
        [p["torque_limit_nm"] for p in pts],
        [100 * p["fraction"] for p in pts],
        "o-",
        color="tab:blue",
        label=f"designed {result.kind} (one design per limit)",
    )
    for name, (peak, frac) in (reference or {}).items():
        ax.plot([peak], [100 * frac], "s", ms=8, label=name)
    ax.axvline(result.cfg.torque_limit_nm, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("torque limit (Nm): peak actuator torque of every counted start")
    ax.set_ylabel("starts that count (% of the design grid)")
    ax.set_title("viability design: starts stood up against torque")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save(fig, path)
