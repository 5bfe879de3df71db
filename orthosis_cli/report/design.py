"""The gains designed on the nonlinear, torque-limited plant beside the paper's and pole placement's."""

from __future__ import annotations

from pathlib import Path

from orthosis_cli.model.actuators import SPEED_LIMIT_DEG_PER_S
from orthosis_cli.report import manifest
from orthosis_cli.report.common import TORQUE_LIMIT_NM, dominant_failure, json_of, map_fractions, ms, wall_time


def section_design(out: Path) -> list[str]:
    """The viability designs against the paper's gains and pole placement's (`synthesize --objective viability`).

    One row per compared controller (the manifest's ``grid``, ``held``, ``sim`` and ``analyze`` files)
    and a paragraph per design (``design_mbc.json``, ``design_lqr.json``).  Empty when the folder has
    no ``grid`` map of ``design_mbc``.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    from orthosis_cli.sim.viability_store import read_map, speed_summary

    if not manifest.load(out).path(out, "grid", ".json", name="design_mbc").exists():
        return []
    lines = [
        "",
        "## Beyond the paper: gains designed on the nonlinear, torque-limited plant "
        "(`synthesize --objective viability`)",
        "",
        "Every controller on `configs/paper/model.yaml` (the pendulum's 10.47 kg in the ZMP). *Viable within "
        f"{TORQUE_LIMIT_NM:g} Nm*: viable cells (no hyperextension, no ZMP exit, not destabilised) whose peak "
        "torque is within the actuators' short-duration limit (Sect. 2). Default grid: configs/paper/viability.yaml "
        "(13 x 33); held-out grid: twice as fine, offset by half a cell (24 x 64, no design cell on it). *Peak "
        f"speed*: the fastest knee or hip of the default grid's viable cells, and how many viable cells ran faster "
        f"than the actuators' {SPEED_LIMIT_DEG_PER_S:g} deg/s (Sect. 2), where the rig faults (SPEED); no map "
        "judges it (`judging.speed_limit_deg_s` would).",
        "",
        "| structure | controller | viable within limit, default grid | held-out grid | viable (any torque), default "
        f"| peak speed, viable cells (above {SPEED_LIMIT_DEG_PER_S:g} deg/s) "
        "| peak torque, crouch | settling (2 deg), crouch | J (Eq. 18) | linearised loop |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    m = manifest.load(out)
    for structure, rows in m.by_structure().items():
        for name, label in rows:
            g = map_fractions(m.path(out, "grid", name=name))
            h = map_fractions(m.path(out, "held", name=name))
            sim = json_of(out, m.path(out, "sim", name=name).stem)
            ana = json_of(out, m.path(out, "analyze", name=name).stem)
            if g is None or h is None or sim is None or ana is None:
                continue
            sp = speed_summary(read_map(m.path(out, "grid", name=name)))
            lines.append(
                f"| {structure} | {label} | {100 * g['within']:.1f}% | {100 * h['within']:.1f}% | "
                f"{100 * g['viable']:.1f}% | {sp['viable_peak_deg_s']:.0f} deg/s ({sp['viable_over_limit']}) | "
                f"{sim['peak_torque_nm']:.2f} Nm | {ms(sim['settling_time_s'])} | "
                f"{ana['J']['J']:.3g} | {'stable' if ana['stable'] else 'unstable'} |"
            )
    for kind in ("mbc", "lqr"):
        d = json_of(out, f"design_{kind}")
        if d is None:
            continue
        held = d.get("held_out") or {}
        lines += [
            "",
            f"Design `{d['type']}` (seed {d['seed']}): {d['evaluations']} candidates, {d['generations']} "
            f"generations, {wall_time(d['wall_time_s'], '.0f')} on {d['executor']}; on its own design grid "
            f"{100 * d['design']['fraction_counted']:.1f}% of {d['design']['cells']} cells count (viable, within "
            f"{d['torque_limit_nm']:g} Nm and settled), held out "
            f"{100 * held.get('fraction_counted', float('nan')):.1f}% "
            f"of {held.get('cells', 0)}; the crouch of Sect. 4.1 counts: {d['score']['crouch_counts']}. Dominant "
            "failure on the held-out grid: "
            f"{dominant_failure(out / f'cmp_design_{kind}_held.h5')}.",
            "",
            "Pareto front (re-designed at each torque limit): "
            + "; ".join(f"{p['torque_limit_nm']:g} Nm: {100 * p['fraction']:.1f}%" for p in d["pareto"])
            + f" of the design grid ([figure](pareto_{kind}.png)).",
        ]
    lines += ["", "Maps of the designs: [MBC](cmp_design_mbc_grid.png), [LQR structure](cmp_design_lqr_grid.png)."]
    lib = json_of(out, "library")
    if lib is not None:
        levels = ", ".join(f"level {k}: {v}" for k, v in lib["margin_levels"].items())
        lines += [
            "",
            f"Plan and track (`orthosis plan --library`, docs/plan.md): {lib['plans']} plans, one for each of "
            f"{lib['savable_cells'] - len(lib['no_plan'])} of the savable map's {lib['savable_cells']} savable starts "
            f"and the crouch of Sect. 4.1 (margins {levels}); {len(lib['no_plan'])} without a plan at any level "
            f"(a run from there tracks the nearest planned start's); wall time: median "
            f"{wall_time(lib['plan_seconds_median'])} a plan, {wall_time(lib['wall_seconds'], '.0f')} in all. "
            "A run tracks the blend of the plans at the corners of the triangle (in knee and hip) that holds its "
            "start, weighted by the start's barycentric coordinates (the nearest plan outside the triangles). "
            "Its crouch beside the paper MBC's: [figure](plan_track_vs_mbc.png).",
        ]
    rig = json_of(out, "rig_plan_track")
    if rig is not None:
        m = rig["metrics"]["truth_left"]
        faults = rig.get("faults") or []
        lines += [
            "",
            "Plan and track on the virtual rig (`run-rig`, Sect. 4.1's crouch, 5 s, the default non-idealities of "
            f"`configs/rig/truth.yaml`, rig_plan_track.h5): device {rig['device_state']}, "
            f"{len(faults)} fault{'' if len(faults) == 1 else 's'}, {rig['device']['missed_command_periods']} "
            f"missed command periods; the largest joint error at the end {m['final_error_deg']:.2f} deg, peak "
            f"torque {m['peak_torque_nm']:.2f} Nm, settled at {ms(m['settling_time_s'])}.",
        ]
    return lines


def stand_up_figure(out: Path) -> Path | None:
    """Plan and track's crouch-to-stand beside the paper MBC's from the same start (Sect. 4.1's crouch).

    Reads the ``sim`` runs of ``plan_track`` and ``paper_mbc`` and writes ``plan_track_vs_mbc.png``;
    None when either run is missing.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    m = manifest.load(out)
    a, b = m.path(out, "sim", name="plan_track"), m.path(out, "sim", name="paper_mbc")
    if not (a.exists() and b.exists()):
        return None
    from orthosis_cli.plots.sim import trajectory_figure
    from orthosis_cli.sim.simulate import read_trajectory

    return trajectory_figure(
        read_trajectory(a), out / "plan_track_vs_mbc.png", compare=read_trajectory(b), compare_label="paper MBC"
    )
