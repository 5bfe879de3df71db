"""The robustness of every compared controller (`orthosis robustness`), and its figures."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from orthosis_cli.report import manifest
from orthosis_cli.report.common import json_of

#: the MPC's robustness summary in the results folder (Makefile: rob_mpc)
MPC_ROBUSTNESS = "rob_mpc"


def section_robustness(out: Path) -> list[str]:
    """The robustness of every compared controller, one column per criterion (`orthosis robustness`).

    Read from the manifest's ``robustness`` summaries; empty when the folder has none.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    from orthosis_cli.sim.robustness import CRITERIA

    m = manifest.load(out)
    found = {
        name: d
        for name, _ in m.compared_rows()
        if (d := json_of(out, m.path(out, "robustness", name=name).stem)) is not None
    }
    sims = {name: m.path(out, "sim", name=name).stem for name in found}
    mpc = json_of(out, MPC_ROBUSTNESS)
    if mpc is not None:  # not a compared controller of the manifest: its maps and designs are its own (report/mpc.py)
        found["mpc"], sims["mpc"] = mpc, "mpc_sim"
    if not found:
        return []
    lines = [
        "",
        "## Robustness (`orthosis robustness`, beyond Sect. 6's second limitation)",
        "",
        "The crouch-to-stand of Sect. 4.1 on `configs/paper/model.yaml` under one perturbation per run; a run "
        "succeeds when viable and within 2 deg of upright after 5 s. Scores: shares of successful runs (noise "
        "criteria: of levels whose repetitions succeed more than half the time), overall: their mean. "
        "Criterion 2 draws models with 5% relative standard error per parameter.",
        "",
        "| controller | " + " | ".join(CRITERIA) + " | overall | robust map: mean P(viable) |",
        "| --- " * (len(CRITERIA) + 3) + "|",
    ]
    for name, d in found.items():
        cells = " | ".join(f"{100 * d['criteria'][c]['score']:.0f}%" if c in d["criteria"] else "-" for c in CRITERIA)
        mp = d.get("map_mean_p_viable")
        lines.append(
            f"| {name} | {cells} | {100 * d['overall_score']:.0f}% | {'-' if mp is None else f'{100 * mp:.0f}%'} |"
        )
    nominal_fails = []
    for name in found:
        sim = json_of(out, sims[name])
        if sim is None:
            continue
        checks = (
            ("the ZMP leaves the feet", sim["zmp_exit"]),
            ("the knee hyperextends", sim["hyperextended"]),
            ("it does not settle within 2 deg", sim["settling_time_s"] is None),
        )
        why = [w for w, bad in checks if bad]
        if why:
            nominal_fails.append(f"{name} ({', '.join(why)})")
    best = max(found, key=lambda n: found[n]["overall_score"])
    diffs = {
        c: max(found[n]["criteria"][c]["score"] for n in found) - min(found[n]["criteria"][c]["score"] for n in found)
        for c in CRITERIA
        if all(c in found[n]["criteria"] for n in found)
    }
    widest = max(diffs, key=lambda c: diffs[c]) if diffs else "-"
    lines += [
        "",
        f"Most robust on this plant: {best} (overall {100 * found[best]['overall_score']:.0f}%); the criterion on "
        f"which the controllers differ most: {widest}. Figures: [bars](robustness.png); robust maps "
        + ", ".join(f"[{n}](robust_map_{n}.png)" for n in found if "map_mean_p_viable" in found[n])
        + ".",
    ]
    if mpc is not None:
        lines += ["", _mpc_sweeps(mpc, [d for n, d in found.items() if n != "mpc"])]
    if nominal_fails:
        lines += [
            "",
            "The unperturbed crouch already fails for " + "; ".join(nominal_fails) + ": every criterion of these "
            "controllers starts from a failing run, so their scores are near 0 and say little about their "
            "sensitivity. The designs were required to stand up from this crouch.",
        ]
    return lines


def _mpc_sweeps(mpc: dict[str, Any], others: list[dict[str, Any]]) -> str:
    """What the MPC's row ran, beside the others' sweeps (make reproduce runs it on coarser ones)."""
    runs = {c: d["runs"] for c, d in mpc["criteria"].items()}
    theirs = {c: d["runs"] for c, d in others[0]["criteria"].items()} if others else runs
    text = (
        "The MPC (rob_mpc.h5) runs period by period, each run about 500 solves, so its runs stop at their first "
        "failure (which decides them) and "
    )
    if runs == theirs:
        return text + "its sweeps are the others' (" + ", ".join(f"{c} {n}" for c, n in runs.items()) + " runs)."
    return (
        text
        + "its sweeps are coarser than the others' (runs per criterion, the MPC's against theirs: "
        + ", ".join(f"{c} {runs[c]}/{theirs.get(c, '-')}" for c in runs)
        + "); `make reproduce ROBUST=fine` runs it on theirs. It has no robust map."
    )


def robustness_figures(out: Path) -> None:
    """The bar chart of every robustness artefact in ``out`` and each one's robust map.

    Reads the ``robustness`` artefacts and writes ``robustness.png`` and ``robust_map_*.png`` (for artefacts with a
    map) into the same folder; nothing when there is no robustness artefact.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    from orthosis_cli.plots.robustness import robust_map_figure, robustness_figure
    from orthosis_cli.sim.robustness_store import read

    m = manifest.load(out)
    arts = {name: read(p) for name, _ in m.compared_rows() if (p := m.path(out, "robustness", name=name)).exists()}
    if (out / f"{MPC_ROBUSTNESS}.h5").exists():
        arts["mpc"] = read(out / f"{MPC_ROBUSTNESS}.h5")
    if not arts:
        return
    robustness_figure({n: a.as_scores() for n, a in arts.items()}, out / "robustness.png")
    for n, a in arts.items():
        if a.map is not None:
            robust_map_figure(a.map["knee_deg"], a.map["hip_deg"], a.map["p_viable"], out / f"robust_map_{n}.png", n)
