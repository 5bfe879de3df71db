"""Nonlinear MPC (`configs/paper/mpc.yaml`): the crouch, the default grid beside plan and track, the rig."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from orthosis_cli.report import manifest
from orthosis_cli.report.common import TORQUE_LIMIT_NM, json_of, ms, stood_up


def _solves(d: dict[str, Any]) -> str:
    from orthosis_cli.artefacts import reproducible

    fallbacks = f"fallbacks to the upright LQR: {d['solve_fallbacks']}"
    if reproducible():  # the solve times are wall times: left out, as every wall time of a reproducible run
        return f"{d['solves']} solves (their times not recorded; {fallbacks})"
    return (
        f"{d['solves']} solves, median {d['solve_median_ms']:.2f} ms, 99th percentile {d['solve_p99_ms']:.2f} ms, "
        f"worst {d['solve_worst_ms']:.2f} ms against the {d['period_ms']:g} ms period (overruns: "
        f"{d['solve_overruns']}; {fallbacks})"
    )


def section_mpc(out: Path) -> list[str]:
    """The MPC's crouch, its default-grid map beside plan and track's, its rig run and its solve times.

    Reads ``mpc_sim.json``, ``mpc_grid.h5``, ``rig_mpc.json``, ``rob_mpc.json`` and plan and track's ``grid`` map
    and robustness summary; empty when the folder has no ``mpc_sim.json``.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    sim = json_of(out, "mpc_sim")
    if sim is None:
        return []
    lines = [
        "",
        "## Beyond the paper: nonlinear MPC (`type: mpc`, configs/paper/mpc.yaml, docs/mpc.md)",
        "",
        "One real-time iteration (a Gauss-Newton SQP step, HPIPM) every 10 ms of the stand-up's optimal-control "
        "problem over the next 0.5 s, from the measured state, within the torque limit, the knee threshold and the "
        "support region (soft, each less a margin); the upright LQR's cost-to-go ends the horizon.",
        "",
        f"- The crouch of Sect. 4.1 (mpc_sim.h5): settled at {ms(sim['settling_time_s'])}, peak torque "
        f"{sim['peak_torque_nm']:.2f} Nm, knee at most {sim['peak_knee_hyperextension_deg']:.2f} deg, ZMP "
        f"{1000 * sim['zmp_min_m']:.1f}..{1000 * sim['zmp_max_m']:.1f} mm; {_solves(sim)}.",
    ]
    grid = out / "mpc_grid.h5"
    if grid.exists():
        track = manifest.load(out).path(out, "grid", name="plan_track")
        mine = stood_up(grid)
        line = (
            f"- The default grid (mpc_grid.h5, [map](mpc_grid.png), each cell judged to its first failure): "
            f"{100 * mine.mean():.1f}% of the cells stood up (viable, settled, within {TORQUE_LIMIT_NM:g} Nm)"
        )
        if track.exists():
            theirs = stood_up(track)
            if theirs.shape == mine.shape:
                from orthosis_cli.sim.viability_store import read_map

                g = read_map(grid)
                K, H = np.meshgrid(g.knee_deg, g.hip_deg)
                lost = theirs & ~mine
                line += (
                    f", against plan and track's {100 * theirs.mean():.1f}%: plan and track stands up "
                    f"{int(lost.sum())} cells the MPC does not, the MPC {int((mine & ~theirs).sum())} that plan "
                    "and track does not"
                )
                if lost.any():
                    line += (
                        f" (those cells: knee {K[lost].min():.1f}..{K[lost].max():.1f} deg, median hip "
                        f"{np.median(H[lost]):.1f} deg). Why, as far as docs/mpc.md measured it: at the one start "
                        "examined there one real-time iteration a period straightened the knee "
                        "fast, the ZMP reached the heel and the motion could not be stopped inside the feet; a "
                        "longer horizon or stiffer constraints did not help, more SQP steps a period closed most "
                        "of the gap on this grid at a multiple of the solve time"
                    )
        lines.append(line + ".")
    rig = json_of(out, "rig_mpc")
    if rig is not None:
        r = rig["metrics"]["truth_left"]
        faults = rig.get("faults") or []
        dev = rig.get("device", {})
        lines.append(
            "- The virtual rig (rig_mpc.h5, Sect. 4.1's crouch, 5 s, the default non-idealities of "
            f"`configs/rig/truth.yaml`, {rig['timing']} at {rig['control_rate_hz']:g} Hz, the torque held over the "
            f"periods between re-plans): device {rig['device_state']}, {len(faults)} "
            f"fault{'' if len(faults) == 1 else 's'}, {dev.get('missed_command_periods', 0)} missed command periods; "
            f"settled at {ms(r['settling_time_s'])}, the largest joint error at the end {r['final_error_deg']:.2f} "
            f"deg, peak torque {r['peak_torque_nm']:.2f} Nm; {_solves(rig['solve_time'])}."
        )
    rob = json_of(out, "rob_mpc")
    if rob is not None:
        line = f"- Robustness (rob_mpc.h5, the robustness section's table): overall {100 * rob['overall_score']:.0f}%"
        pt_rob = json_of(out, manifest.load(out).path(out, "robustness", name="plan_track").stem)
        if pt_rob is not None:
            line += f" against plan and track's {100 * pt_rob['overall_score']:.0f}%; per criterion, the MPC's against "
            line += "theirs: " + ", ".join(
                f"{c} {100 * d['score']:.0f}/{100 * pt_rob['criteria'][c]['score']:.0f}%"
                for c, d in rob["criteria"].items()
                if c in pt_rob["criteria"]
            )
        lines.append(line + " (why: docs/mpc.md).")
    lines.append(
        "- Not run: the design search (its candidates are compiled laws of the state, searched in the batch "
        "engine; this law solves an optimal-control problem each period)."
    )
    return lines
