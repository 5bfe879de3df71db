"""The ceiling (`orthosis savable`) and each compared controller's fraction of the possible."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from orthosis_cli.config import parse_yaml
from orthosis_cli.report import manifest
from orthosis_cli.report.common import TORQUE_LIMIT_NM, json_of, stood_up, wall_time
from orthosis_cli.sim.verdict import SavableOutcome


def section_savable(out: Path) -> list[str]:
    """The ceiling (`orthosis savable`) and each compared controller's fraction of the possible.

    Reads ``savable.h5`` and, on the same grid, each compared controller's ``savable_grid`` viability map.  Empty
    when the folder has no ``savable.h5``.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    path = out / "savable.h5"
    if not path.exists():
        return []
    from orthosis_cli.savable.store import read_savable

    smap = read_savable(path)
    fr = smap.fractions
    savable = smap.outcome == SavableOutcome.SAVABLE
    n_sav = int(savable.sum())
    spc = json_of(out, "savable") or {}
    secs = spc.get("solver_seconds_per_cell")
    lim = smap.maps["replay_defect_deg"][savable]
    div = smap.maps["open_loop_divergence_s"][savable]
    cfg = parse_yaml(str(smap.attrs.get("config", ""))) or {}
    bound = cfg.get("speed_limit_deg_s") if isinstance(cfg, dict) else None
    speed_limit = f"{bound:g} deg/s" if bound is not None else "no bound (speed_limit_deg_s: null)"
    lines = [
        "",
        "## Beyond the paper: the ceiling, which starts any controller could stand up (`orthosis savable`)",
        "",
        f"Direct collocation (CasADi, IPOPT) of every balanced start of a {smap.knee_deg.size} x "
        f"{smap.hip_deg.size} grid over knee {smap.knee_deg[0]:g}..{smap.knee_deg[-1]:g} deg and hip "
        f"{smap.hip_deg[0]:g}..{smap.hip_deg[-1]:g} deg: a torque history within {TORQUE_LIMIT_NM:g} Nm that ends "
        "in the settling band with the knee below its hyperextension threshold, the ZMP in the support region "
        f"and the knee's and hip's speeds within {speed_limit} throughout, on `configs/paper/model.yaml` "
        "([map](savable.png)).",
        "",
        f"- savable {100 * fr.get('savable', 0):.1f}%, infeasible (IPOPT's local verdict) "
        f"{100 * fr.get('infeasible', 0):.1f}%, undecided {100 * fr.get('undecided', 0):.1f}%, unverified "
        f"(the replay failed) {100 * fr.get('unverified', 0):.1f}%, no balanced start "
        f"{100 * fr.get('no_balanced_ic', 0):.1f}%"
        + (f"; IPOPT {wall_time(secs, '.2f')} a cell." if secs is not None else "."),
    ]
    if n_sav:
        lines.append(
            f"- replay of the {n_sav} savable optima, interval by interval on the compiled RK4 at 1 ms: largest "
            f"angle defect {np.nanmax(lim):.3f} deg, fastest knee or hip "
            f"{np.nanmax(smap.maps['replay_speed_deg_s'][savable]):.0f} deg/s; one open-loop run of the whole "
            "horizon leaves 0.1 deg after a "
            f"median {np.nanmedian(div):.2f} s (the upright plant is unstable, so no open-loop replay can "
            "check 5 s)."
        )
    if smap.confirmation is not None:
        counts = json.loads(str(smap.attrs.get("confirmation_counts", "{}"))) or _counts(smap.confirmation)
        lines.append(
            f"- confirmation (IPOPT's infeasible is a local verdict): {counts.get('cells', 0)} infeasible cells solved "
            f"again from {counts.get('starts', 'their')} other starts (the optima of their savable neighbours and the "
            "runs of the `--confirm-with` controllers): "
            f"{counts.get('savable_from_neighbour', 0)} savable from a neighbour's optimum, "
            f"{counts.get('savable_from_controller', 0)} from a controller's run, {counts.get('unverified', 0)} "
            f"unverified (an optimum the replay rejects), {counts.get('confirmed_infeasible', 0)} confirmed "
            f"infeasible, {counts.get('no_other_start', 0)} infeasible with no other start."
        )
    else:
        lines.append("- not confirmed: the infeasible cells are IPOPT's first verdicts (a sharded map).")
    lines += [
        "",
        "| structure | controller | stands up (viable, settled, within the limit) | fraction of the possible "
        "| cells it stands up that savable calls infeasible | cells it stands up left undecided or unverified | map |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    m = manifest.load(out)
    # the compared controllers, then the MPC (beyond them: the batch engine's robustness and design cannot run it)
    entries = [(s, lab, m.path(out, "savable_grid", name=n)) for s, rows in m.by_structure().items() for n, lab in rows]
    entries.append(("MPC", "nonlinear MPC, one real-time iteration every 10 ms", out / "sav_mpc.h5"))
    for structure, label, vpath in entries:
        if not vpath.exists():
            continue
        saved = stood_up(vpath)
        if saved.shape != smap.outcome.shape:
            continue
        both = int((saved & savable).sum())
        wrong = int((saved & (smap.outcome == SavableOutcome.INFEASIBLE)).sum())
        limbo = int((saved & np.isin(smap.outcome, (SavableOutcome.UNDECIDED, SavableOutcome.UNVERIFIED))).sum())
        share = f"{100 * both / n_sav:.1f}% ({both} of {n_sav})" if n_sav else "n/a"
        png = vpath.with_suffix(".png")
        link = f"[map]({png.name})" if png.exists() else ""
        row = f"| {structure} | {label} | {100 * saved.mean():.1f}% | {share} | {wrong} | {limbo} | {link} |"
        lines.append(row)
    lines += [
        "",
        "A start a controller stands up within the limit is a feasible point of its savable problem, so the infeasible "
        "column must be 0; a start it stands up that savable leaves undecided or unverified is counted in neither "
        "share.",
    ]
    return lines


def _counts(confirmation: Any) -> dict[str, int]:
    from orthosis_cli.savable.confirm import CONFIRMATION_NAMES

    counts = {name: int(np.count_nonzero(confirmation == k)) for k, name in enumerate(CONFIRMATION_NAMES)}
    return counts | {"cells": int(np.count_nonzero((confirmation >= 1) & (confirmation <= 4)))}
