"""``orthosis report RESULTS_DIR``: the reproduction report as Markdown.

Every number printed here is read from the artefacts that ``make reproduce``
wrote, or computed by the model code; none is typed in.  The paper's values
appear beside them for comparison only.
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from orthosis_cli import artefacts
from orthosis_cli.control.controllers import mbc_basis
from orthosis_cli.control.linearize import nullspace_ratios
from orthosis_cli.errors import ConfigError, InputNotFoundError
from orthosis_cli.jobs import JobResult
from orthosis_cli.model.io import load_model


def _fmt_eigs(eigs: list[list[float]]) -> str:
    return ", ".join(f"{re:.3f}{im:+.3f}i" if abs(im) > 1e-9 else f"{re:.3f}" for re, im in eigs)


def section_model(out: Path) -> list[str]:
    """The assembled model's Phi (``model.h5``), its Eq. 16 coefficients and Appendix 1 null-space ratios.

    The ratios of Table 6 as printed are added when ``configs/paper/model.yaml`` is found from the working
    directory.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    m = load_model(out / "model.h5")
    lines = ["## Model (Eq. 11, Table 6)", ""]
    if m.name or m.params.description:  # the model's own words about what it is
        lines += [" ".join(p for p in (f"**{m.name}**." if m.name else "", m.params.description) if p), ""]
    lines += ["| parameter | assembled |", "| --- | --- |"]
    for i, v in enumerate(m.phi_full, start=1):
        lines.append(f"| Phi_{i} | {v:.5g} |")
    P0, Pk, _, Dk = mbc_basis(m)
    lines += [
        "",
        "## Eq. 16 coefficients from the model",
        "",
        f"- dL'/dq at upright: {', '.join(f'{v:.2f}' for v in Pk[1, 0])} (paper 65, 37, 12)",
        f"- gravity-compensation slopes of G2: {', '.join(f'{v:.2f}' for v in P0[0])} (paper -37, -37, -12)",
        f"- dL/dqdot at upright: {', '.join(f'{v:.3f}' for v in Dk[0, 0])} (paper 4.9, 2.9, 1.0)",
        f"- ankle zero-moment angle theta* = {m.ankle.theta_star:.5f} rad, "
        f"stiffness there {m.ankle.upright_stiffness:.2f} Nm/rad",
    ]
    r2, r3 = nullspace_ratios(m)
    lines += ["", f"Appendix 1 null-space ratios, assembled model: qd2/qd1 = {r2:.4f}, qd3/qd1 = {r3:.4f}"]
    table6 = Path("configs/paper/model.yaml")
    if table6.exists():
        t2, t3 = nullspace_ratios(load_model(table6))
        lines.append(
            f"and from Table 6 as printed (configs/paper/model.yaml): {t2:.4f}, {t3:.4f} (paper -2.3243, 1.7993)"
        )
    return lines


def section_identified(out: Path) -> list[str]:
    """The identified model (``model_identified.h5``) against Table 6, with standard errors.

    Empty when the folder has no identified model.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    f = out / "model_identified.h5"
    if not f.exists():
        return []
    ident = load_model(f)
    ref = load_model(out / "model.h5")
    se = ident.params.standard_errors
    lines = [
        "",
        "## Identified model (identify-* on datasets/, then Eq. 11) against Table 6",
        "",
        "| parameter | Table 6 (Eq. 11 from Tables 4-5) | identified | std. error | relative error |",
        "| --- | --- | --- | --- | --- |",
    ]
    for i, (a, b) in enumerate(zip(ref.phi_full, ident.phi_full, strict=True), start=1):
        s = f"{se.phi[i - 1]:.2g}" if se is not None and se.phi is not None else "-"
        lines.append(f"| Phi_{i} | {a:.5g} | {b:.5g} | {s} | {100 * (b - a) / abs(a):+.2f}% |")
    names = ("k_p", "k_d", "theta_p", "theta_d", "theta_0", "beta")
    ankle_se = se.ankle if se is not None and se.ankle is not None else [float("nan")] * 6
    for n, a, b, e in zip(
        names, ref.params.ankle_stiffness.as_tuple(), ident.params.ankle_stiffness.as_tuple(), ankle_se, strict=True
    ):
        lines.append(f"| {n} | {a:.5g} | {b:.5g} | {e:.2g} | {100 * (b - a) / abs(a):+.2f}% |")
    return lines


def section_analyze(out: Path) -> list[str]:
    """The closed-loop linearisations (``analyze_*.json``) beside the paper's Appendix 2 eigenvalues.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    lines = ["", "## Closed-loop linearisation (`orthosis analyze`)", ""]
    lines += ["| controller | friction mode | J | stable | eigenvalues |", "| --- | --- | --- | --- | --- |"]
    for name in ("analyze_mbc", "analyze_mbc_table7_mode", "analyze_lqr", "analyze_synth_mbc", "analyze_synth_lqr"):
        f = out / f"{name}.json"
        if not f.exists():
            continue
        d = json.loads(f.read_text())
        lines.append(
            f"| {name.removeprefix('analyze_')} | {d['friction_mode']} | {d['J']['J']:.3f} | {d['stable']} | "
            f"{_fmt_eigs(d['eigenvalues'])} |"
        )
    lines += [
        "",
        "Paper (Appendix 2): -49.60, -44.12, -35.88, -2.792, -2.786±0.205i, J about 4.0. "
        "Its printed gains are rounded, so eigenvalues from them differ (see README).",
    ]
    return lines


def section_synthesis(out: Path) -> list[str]:
    """The gain syntheses (``synth_mbc.json``, ``synth_lqr.json``) and their nonlinear screens.

    Empty when the folder has neither.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    lines = ["", "## Gain synthesis (`orthosis synthesize`, Sect. 3.1, 4.1)", ""]
    lines += [
        "| type | starts | selection | chosen J (start) | screen passed | chosen on the screen | "
        "lowest J (start) | lowest-J on the screen | wall time |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    found = False
    for kind in ("mbc", "lqr"):
        d = _json(out, f"synth_{kind}")
        if d is None:
            continue
        found = True
        sc = d.get("screen")
        passed = f"{sc['passed']} of {sc['screened']}" if sc else "-"
        chosen = ", ".join(sc["chosen"]["outcomes"]) if sc else "-"
        low = sc["lowest_J"] if sc else None
        low_txt = f"{low['J']:.3f} ({low['start']})" if low else "-"
        low_out = ", ".join(low["outcomes"]) if low else "-"
        lines.append(
            f"| {kind} | {d['n_starts']} | {d['selection']} | {d['J']['J']:.3f} ({d['chosen_start']}) | {passed} | "
            f"{chosen} | {low_txt} | {low_out} | {d['wall_time_s']:.1f} s |"
        )
    if not found:
        return []
    ic = next((d["screen"] for k in ("mbc", "lqr") if (d := _json(out, f"synth_{k}")) and d.get("screen")), None)
    if ic is not None:
        where = "; ".join(f"knee {k:g}, hip {h:g} deg" for k, h in ic["initial_conditions_deg"])
        lines += [
            "",
            f"The screen stands each feasible start's gains up on the full nonlinear plant from {where} "
            f"(accepted outcomes: {', '.join(ic['accept'])}). Counts over all starts: "
            + "; ".join(
                f"{k.upper()} " + ", ".join(f"{n} {name}" for name, n in d["screen"]["counts"].items())
                for k in ("mbc", "lqr")
                if (d := _json(out, f"synth_{k}")) and d.get("screen")
            )
            + ".",
        ]
    return lines


def _json(out: Path, name: str) -> dict[str, Any] | None:
    f = out / f"{name}.json"
    return json.loads(f.read_text()) if f.exists() else None


def _ms(v: float | None) -> str:
    return "not settled" if v is None else f"{v:.2f} s"


def section_simulation(out: Path) -> list[str]:
    """The crouch-to-stand simulations (``sim_*.json``) against Sect. 4.1, and the ZMP by foot mass.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    rows = [
        ("MBC, full friction", "sim_mbc", "15.5 Nm", "2.7 s"),
        ("MBC, frictionless", "sim_mbc_frictionless", "", "2.7 s"),
        ("LQR, full friction", "sim_lqr", "21.3 Nm", "0.5 s"),
        ("synthesized MBC, full friction", "sim_synth_mbc", "", ""),
        ("synthesized LQR, full friction", "sim_synth_lqr", "", ""),
    ]
    lines = [
        "",
        "## Crouch-to-stand in simulation (`orthosis simulate`, Sect. 4.1)",
        "",
        "From knee -23.6 deg, hip 54.0 deg, ankle balanced, at rest, 5 s. ZMP with the pendulum's own mass.",
        "",
        "| plant | peak torque | paper | settling (2 deg) | paper | ZMP min..max | time outside support "
        "| knee hyperext. |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for label, name, p_peak, p_settle in rows:
        d = _json(out, name)
        if d is None:
            continue
        lines.append(
            f"| {label} | {d['peak_torque_nm']:.2f} Nm | {p_peak} | {_ms(d['settling_time_s'])} | {p_settle} | "
            f"{1000 * d['zmp_min_m']:.1f}..{1000 * d['zmp_max_m']:.1f} mm | {d['zmp_time_outside_s']:.3f} s | "
            f"{d['peak_knee_hyperextension_deg']:.2f} deg |"
        )
    lines += [
        "",
        "Where the knee snaps into hyperextension the feet momentarily unload (vertical reaction near zero),",
        "so the computed ZMP diverges there; such runs count as ZMP exits.",
    ]
    lines += ["", "ZMP against the mass the feet carry (the paper reports no exit; the mass is not given):", ""]
    lines += ["| controller | mass | ZMP min | time outside |", "| --- | --- | --- | --- |"]
    for c in ("mbc", "lqr"):
        d0 = _json(out, f"sim_{c}")
        if d0 is not None:
            lines.append(
                f"| {c} | pendulum (10.47 kg) | {1000 * d0['zmp_min_m']:.1f} mm | {d0['zmp_time_outside_s']:.3f} s |"
            )
        for m in (23, 24):
            d = _json(out, f"sim_{c}_{m}kg")
            if d is not None:
                lines.append(f"| {c} | {m} kg | {1000 * d['zmp_min_m']:.1f} mm | {d['zmp_time_outside_s']:.3f} s |")
    return lines


def section_viability(out: Path) -> list[str]:
    """The regions of viability (``viability_mbc.json``, ``viability_lqr.json``) against Sect. 4.2.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    lines = ["", "## Regions of viability (`orthosis viability`, Sect. 4.2)", ""]
    names = ("viable", "knee_hyperextension", "zmp_exit", "both", "destabilised", "no_balanced_ic")
    lines += ["| controller | " + " | ".join(names) + " | hyperextension in total | paper |"]
    lines += ["| --- " * (len(names) + 3) + "|"]
    paper = {"mbc": "about 30% hyperextend, none destabilise", "lqr": "about 44% hyperextend, none destabilise"}
    for c in ("mbc", "lqr"):
        d = _json(out, f"viability_{c}")
        if d is None:
            continue
        f = d["fractions"]
        hyper = f["knee_hyperextension"] + f["both"]
        cells = " | ".join(f"{100 * f[n]:.1f}%" for n in names)
        lines.append(f"| {c} | {cells} | {100 * hyper:.1f}% | {paper[c]} |")
    lines += ["", "Default grid: configs/paper/viability.yaml (the paper does not give its grid)."]
    return lines


def section_rig(out: Path) -> list[str]:
    """Crouch-to-stand on the virtual rig (``rig_mbc.json``, ``rig_lqr.json``), one row per metrics view.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    lines = ["", "## Crouch-to-stand on the virtual rig (`orthosis run-rig`, Sect. 5)", ""]
    lines += ["| controller | view | peak torque | settling | ZMP min..max | knee hyperext. |", "| --- " * 6 + "|"]
    for c in ("mbc", "lqr"):
        d = _json(out, f"rig_{c}")
        if d is None:
            continue
        for view, m in d["metrics"].items():
            lines.append(
                f"| {c} | {view} | {m['peak_torque_nm']:.2f} Nm | {_ms(m['settling_time_s'])} | "
                f"{1000 * m['zmp_min_m']:.1f}..{1000 * m['zmp_max_m']:.1f} mm | "
                f"{m['peak_knee_hyperextension_deg']:.2f} deg |"
            )
    lines += [
        "",
        "Non-idealities as in configs/rig/truth.yaml (sensor noise, chatter, extra Coulomb friction, limits).",
    ]
    return lines


#: the controllers make reproduce compares on the shipped model, by structure
COMPARED = {
    "MBC": (("paper_mbc", "paper's gains (Eq. 22)"), ("synth_mbc", "pole placement, screened"),
            ("design_mbc", "viability design")),
    "LQR structure": (("paper_lqr", "paper's gains (Eq. 25)"), ("synth_lqr", "pole placement, screened"),
                      ("design_lqr", "viability design (P, D)")),
}  # fmt: skip
TORQUE_LIMIT_NM = 17.2


def _map_fractions(path: Path, limit: float = TORQUE_LIMIT_NM) -> dict[str, float] | None:
    """Viable share of a viability map, and viable with every peak torque within ``limit``."""
    if not path.exists():
        return None
    from orthosis_cli.sim.viability_store import read_map

    m = read_map(path)
    viable = m.outcome == 0
    within = viable & (m.maps["peak_torque_nm"] <= limit)
    return {"viable": float(viable.mean()), "within": float(within.mean()), "cells": float(viable.size)}


def _dominant_failure(path: Path) -> str:
    """The most frequent failure of a map's cells and where on the map it sits."""
    from orthosis_cli.sim.viability import OUTCOME_NAMES
    from orthosis_cli.sim.viability_store import read_map

    m = read_map(path)
    codes, counts = np.unique(m.outcome[(m.outcome > 0) & (m.outcome < 5)], return_counts=True)
    if codes.size == 0:
        return "none"
    c = int(codes[np.argmax(counts)])
    K, H = np.meshgrid(m.knee_deg, m.hip_deg)
    sel = m.outcome == c
    return (
        f"{OUTCOME_NAMES[c]} ({100 * counts.max() / m.outcome.size:.0f}% of the cells; knee "
        f"{K[sel].min():.0f}..{K[sel].max():.0f} deg, median hip {np.median(H[sel]):.0f} deg)"
    )


def section_design(out: Path) -> list[str]:
    """The viability designs against the paper's gains and pole placement's (`synthesize --objective viability`).

    One row per compared controller (``cmp_*_grid.h5``, ``cmp_*_held.h5``, ``cmp_*_sim.json``,
    ``cmp_*_analyze.json``) and a paragraph per design (``design_mbc.json``, ``design_lqr.json``).
    Empty when the folder has no ``cmp_design_mbc_grid.json``.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    if not (out / "cmp_design_mbc_grid.json").exists():
        return []
    lines = [
        "",
        "## Beyond the paper: gains designed on the nonlinear, torque-limited plant "
        "(`synthesize --objective viability`)",
        "",
        "Every controller on `configs/paper/model.yaml` (the pendulum's 10.47 kg in the ZMP). *Viable within "
        f"{TORQUE_LIMIT_NM:g} Nm*: viable cells (no hyperextension, no ZMP exit, not destabilised) whose peak "
        "torque is within the actuators' short-duration limit (Sect. 2). Default grid: configs/paper/viability.yaml "
        "(13 x 33); held-out grid: twice as fine, offset by half a cell (24 x 64, no design cell on it).",
        "",
        "| structure | controller | viable within limit, default grid | held-out grid | viable (any torque), default "
        "| peak torque, crouch | settling (2 deg), crouch | J (Eq. 18) | linearised loop |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for structure, rows in COMPARED.items():
        for name, label in rows:
            g = _map_fractions(out / f"cmp_{name}_grid.h5")
            h = _map_fractions(out / f"cmp_{name}_held.h5")
            sim = _json(out, f"cmp_{name}_sim")
            ana = _json(out, f"cmp_{name}_analyze")
            if g is None or h is None or sim is None or ana is None:
                continue
            lines.append(
                f"| {structure} | {label} | {100 * g['within']:.1f}% | {100 * h['within']:.1f}% | "
                f"{100 * g['viable']:.1f}% | {sim['peak_torque_nm']:.2f} Nm | {_ms(sim['settling_time_s'])} | "
                f"{ana['J']['J']:.3g} | {'stable' if ana['stable'] else 'unstable'} |"
            )
    for kind in ("mbc", "lqr"):
        d = _json(out, f"design_{kind}")
        if d is None:
            continue
        held = d.get("held_out") or {}
        lines += [
            "",
            f"Design `{d['type']}` (seed {d['seed']}): {d['evaluations']} candidates, {d['generations']} "
            f"generations, {d['wall_time_s']:.0f} s on {d['executor']}; on its own design grid "
            f"{100 * d['design']['fraction_counted']:.1f}% of {d['design']['cells']} cells count (viable, within "
            f"{d['torque_limit_nm']:g} Nm and settled), held out "
            f"{100 * held.get('fraction_counted', float('nan')):.1f}% "
            f"of {held.get('cells', 0)}; the crouch of Sect. 4.1 counts: {d['score']['crouch_counts']}. Dominant "
            "failure on the held-out grid: "
            f"{_dominant_failure(out / f'cmp_design_{kind}_held.h5')}.",
            "",
            "Pareto front (re-designed at each torque limit): "
            + "; ".join(f"{p['torque_limit_nm']:g} Nm: {100 * p['fraction']:.1f}%" for p in d["pareto"])
            + f" of the design grid ([figure](pareto_{kind}.png)).",
        ]
    lines += ["", "Maps of the designs: [MBC](cmp_design_mbc_grid.png), [LQR structure](cmp_design_lqr_grid.png)."]
    return lines


def section_robustness(out: Path) -> list[str]:
    """The robustness of every compared controller, one column per criterion (`orthosis robustness`).

    Read from the ``rob_*.json`` summaries; empty when the folder has none.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    from orthosis_cli.sim.robustness import CRITERIA

    found = {name: d for name, _ in sum(COMPARED.values(), ()) if (d := _json(out, f"rob_{name}")) is not None}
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
        sim = _json(out, f"cmp_{name}_sim")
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
        + ", ".join(f"[{n}](robust_map_{n}.png)" for n in found)
        + ".",
    ]
    if nominal_fails:
        lines += [
            "",
            "The unperturbed crouch already fails for " + "; ".join(nominal_fails) + ": every criterion of these "
            "controllers starts from a failing run, so their scores are near 0 and say little about their "
            "sensitivity. The designs were required to stand up from this crouch.",
        ]
    return lines


VARIANTS = (
    ("paper_mbc", "MBC, paper's gains (Eq. 22)"),
    ("paper_lqr", "LQR, paper's gains (Eq. 25)"),
    ("mbc_integral", "MBC + integral action"),
    ("lqr_integral", "LQR + integral action"),
    ("mbc_third", "MBC + third condition"),
)


def _variant_rows(out: Path, plant: str) -> list[str]:
    rows = []
    for name, label in VARIANTS:
        sim = _json(out, f"var_{plant}_{name}_sim")
        if sim is None:
            continue
        fr = _map_fractions(out / f"var_{plant}_{name}_grid.h5")
        rob = _json(out, f"var_{plant}_{name}_rob")
        viable = "-" if fr is None else f"{100 * fr['viable']:.1f}% ({100 * fr['within']:.1f}%)"
        overall = "-" if rob is None else f"{100 * rob['overall_score']:.0f}%"
        an = _json(out, f"var_{plant}_{name}_analyze")
        lin = "-" if an is None else ("stable" if an["stable"] else f"unstable ({an['eigenvalues'][-1][0]:+.2f}/s)")

        def num(v: float | None, unit: str) -> str:
            return "diverged" if v is None else f"{v:.2f} {unit}"

        fell = "fell" if sim["destabilised"] else ("yes" if sim["hyperextended"] else "no")
        rows.append(
            f"| {label} | {_ms(sim['settling_time_s'])} | "
            f"{'-' if sim['destabilised'] else num(sim['final_error_deg'], 'deg')} | "
            f"{num(sim['peak_torque_nm'], 'Nm')} | {fell} | {viable} | {overall} | {lin} |"
        )
    return rows


def section_variants(out: Path) -> list[str]:
    """The future-work controllers of Sect. 6 with and without the foot spring (``var_*``, ``nofoot_synth_*``).

    Parameters
    ----------
    out : Path
        The results folder.
    """
    foot = _variant_rows(out, "foot")
    if not foot:
        return []
    head = [
        "| controller | settling (2 deg) | error at 5 s | peak torque | knee hyperextended (fell) | "
        "viable, default grid (within 17.2 Nm) | robustness overall | linearised loop |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    lines = [
        "",
        "## Beyond the paper: the controllers of its future work (Sect. 6)",
        "",
        "Integral action on the law's proportional errors (clamping anti-windup at 17.2 Nm and a state limit), and "
        "the third condition (a term in the link velocity that L and L'' cannot see), on `configs/paper/model.yaml` "
        "from the crouch of Sect. 4.1 with full friction and bias (5 s), the default viability grid and the default "
        "robustness criteria. Gains: `configs/paper/mbc_integral.yaml`, `lqr_integral.yaml`, `mbc_third.yaml`. "
        "A robustness run succeeds only when the ZMP stays inside the feet: with the pendulum's 10.47 kg every "
        "one of these crouches leaves them (as the paper's own gains do), so their overall scores are near 0.",
        "",
        *head,
        *foot,
    ]
    rig = {c: _json(out, f"var_rig_{c}") for c in ("paper_mbc", "mbc_integral")}
    if all(r is not None for r in rig.values()):
        errs = {c: r["metrics"]["truth_left"]["final_error_deg"] for c, r in rig.items() if r is not None}
        lines += [
            "",
            "On the virtual rig (`run-rig`, 5 s crouch-to-stand, the default non-idealities of "
            f"`configs/rig/truth.yaml`, legs coupled through the pelvis): the largest joint error at the end is "
            f"{errs['paper_mbc']:.2f} deg with the paper's MBC and {errs['mbc_integral']:.2f} deg with integral "
            "action.",
        ]
    nofoot = _variant_rows(out, "nofoot")
    if nofoot:
        lines += [
            "",
            "The same controllers on the plant without the foot spring (`plant.ankle_stiffness: false`, the nominal "
            "pendulum of Sect. 6's fifth limitation):",
            "",
            *head,
            *nofoot,
        ]
    cells = []
    for t in ("mbc", "lqr"):
        rc_f = out / f"nofoot_synth_{t}.rc"
        if not rc_f.exists():
            continue
        rc = int(rc_f.read_text().strip() or "0")
        d = _json(out, f"nofoot_synth_{t}") if rc == 0 else None
        if d is not None:
            sc = d.get("screen") or {}
            cells.append(
                f"{t.upper()}: {d['n_feasible']} of {d['n_starts']} starts feasible and stable, "
                f"{sc.get('passed', 0)} pass the nonlinear screen from the crouch"
            )
        else:
            err = (out / f"nofoot_synth_{t}.err").read_text().strip().splitlines()
            cells.append(f"{t.upper()}: exit {rc}, `{err[-1] if err else ''}`")
    if cells:
        lines += [
            "",
            "Pole placement on the pendulum without the foot spring (seed 0, Eq. 19's gain limits): "
            + "; ".join(cells)
            + ". Without the foot both paper controllers' linearised loops are unstable (table above): the foot's "
            "stiffness does the balancing at upright. The paper's remark that the MBC was easier to synthesise "
            "than the LQR without ankle stiffness cannot be tested within its own gain limits when neither "
            "structure has a stable start there.",
        ]
    return lines


def _saved(path: Path, limit: float = TORQUE_LIMIT_NM) -> Any:
    """Cells of a viability map a controller stands up: viable, settled, peak torque within ``limit``."""
    from orthosis_cli.sim.viability_store import read_map

    m = read_map(path)
    return (m.outcome == 0) & np.isfinite(m.maps["settling_time_s"]) & (m.maps["peak_torque_nm"] <= limit)


def section_savable(out: Path) -> list[str]:
    """The ceiling (`orthosis savable`) and each compared controller's fraction of the possible.

    Reads ``savable.h5`` and, on the same grid, ``sav_cmp_<controller>.h5`` viability maps.  Empty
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
    savable = smap.outcome == 0
    n_sav = int(savable.sum())
    spc = _json(out, "savable") or {}
    secs = spc.get("solver_seconds_per_cell")
    lim = smap.maps["replay_defect_deg"][savable]
    div = smap.maps["open_loop_divergence_s"][savable]
    lines = [
        "",
        "## Beyond the paper: the ceiling, which starts any controller could stand up (`orthosis savable`)",
        "",
        f"Direct collocation (CasADi, IPOPT) of every balanced start of a {smap.knee_deg.size} x "
        f"{smap.hip_deg.size} grid over knee {smap.knee_deg[0]:g}..{smap.knee_deg[-1]:g} deg and hip "
        f"{smap.hip_deg[0]:g}..{smap.hip_deg[-1]:g} deg: a torque history within {TORQUE_LIMIT_NM:g} Nm that ends "
        "in the settling band with the knee below its hyperextension threshold and the ZMP in the support region "
        "throughout, on `configs/paper/model.yaml` ([map](savable.png)).",
        "",
        f"- savable {100 * fr.get('savable', 0):.1f}%, infeasible (IPOPT's local verdict) "
        f"{100 * fr.get('infeasible', 0):.1f}%, undecided {100 * fr.get('undecided', 0):.1f}%, unverified "
        f"(the replay failed) {100 * fr.get('unverified', 0):.1f}%, no balanced start "
        f"{100 * fr.get('no_balanced_ic', 0):.1f}%" + (f"; IPOPT {secs:.2f} s a cell." if secs is not None else "."),
    ]
    if n_sav:
        lines.append(
            f"- replay of the {n_sav} savable optima, interval by interval on the compiled RK4 at 1 ms: largest "
            f"angle defect {np.nanmax(lim):.3f} deg; one open-loop run of the whole horizon leaves 0.1 deg after a "
            f"median {np.nanmedian(div):.2f} s (the upright plant is unstable, so no open-loop replay can "
            "check 5 s)."
        )
    lines += [
        "",
        "| structure | controller | stands up (viable, settled, within the limit) | fraction of the possible "
        "| cells it stands up that savable calls infeasible | cells it stands up left undecided or unverified | map |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for structure, rows in COMPARED.items():
        for name, label in rows:
            vpath = out / f"sav_cmp_{name}.h5"
            if not vpath.exists():
                continue
            saved = _saved(vpath)
            if saved.shape != smap.outcome.shape:
                continue
            both = int((saved & savable).sum())
            wrong = int((saved & (smap.outcome == 1)).sum())
            limbo = int((saved & np.isin(smap.outcome, (2, 3))).sum())
            share = f"{100 * both / n_sav:.1f}% ({both} of {n_sav})" if n_sav else "n/a"
            link = f"[map](sav_cmp_{name}.png)" if (out / f"sav_cmp_{name}.png").exists() else ""
            row = f"| {structure} | {label} | {100 * saved.mean():.1f}% | {share} | {wrong} | {limbo} | {link} |"
            lines.append(row)
    lines += [
        "",
        "A start a controller stands up within the limit is a feasible point of its savable problem, so the infeasible "
        "column must be 0; a start it stands up that savable leaves undecided or unverified is counted in neither "
        "share.",
    ]
    return lines


def robustness_figures(out: Path) -> None:
    """The bar chart of every robustness artefact in ``out`` and each one's robust map.

    Reads ``rob_*.h5`` and writes ``robustness.png`` and ``robust_map_*.png`` (for artefacts with a
    map) into the same folder; nothing when there is no robustness artefact.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    from orthosis_cli.plots.robustness import robust_map_figure, robustness_figure
    from orthosis_cli.sim.robustness_store import read

    arts = {name: read(p) for name, _ in sum(COMPARED.values(), ()) if (p := out / f"rob_{name}.h5").exists()}
    if not arts:
        return
    robustness_figure({n: a.as_scores() for n, a in arts.items()}, out / "robustness.png")
    for n, a in arts.items():
        if a.map is not None:
            robust_map_figure(a.map["knee_deg"], a.map["hip_deg"], a.map["p_viable"], out / f"robust_map_{n}.png", n)


def _issue15_sections(results: Path) -> list[str]:
    """Every printed number beside its reproduction, Appendix 2's gains, the ZMP hypotheses and Sect. 5."""
    from orthosis_cli.jobs import paper_numbers, recover, sect5, zmp_hypotheses

    return (
        recover.section(results)
        + zmp_hypotheses.section(results)
        + sect5.section(results)
        + paper_numbers.section(results)
    )


def markdown(results: Path) -> str:
    """The whole report for the artefacts in ``results`` (what ``make reproduce`` wrote).

    Parameters
    ----------
    results : Path
        The results folder.
    """
    lines = ["# orthosis-cli reproduction report", "", f"Artefacts in `{results}/`.", ""]
    lines += section_model(results)
    lines += section_identified(results)
    lines += section_analyze(results)
    lines += section_synthesis(results)
    lines += section_simulation(results)
    lines += section_viability(results)
    lines += section_rig(results)
    lines += section_design(results)
    lines += section_robustness(results)
    lines += section_variants(results)
    lines += _issue15_sections(results)
    lines += section_savable(results)
    return "\n".join(lines) + "\n"


def run(results: Path, out: Path | None = None, overwrite: bool = False) -> JobResult:
    """Write the report to ``out`` (atomically), or return it as the plain-text output.

    Parameters
    ----------
    results : Path
        The results folder.
    out : Path, optional
        The Markdown file to write; without it the report is the command's output.
    overwrite : bool
        Replace an existing ``out``.
    """
    if not (results / "model.h5").exists():
        raise InputNotFoundError(f"{results}: no model.h5 here; run make reproduce (or the chain) first")
    if out is not None:
        artefacts.check_outputs(overwrite, out, out_formats=("markdown",))
    text = markdown(results)
    if out is not None:
        with contextlib.suppress(ConfigError):  # without matplotlib (the plot extra) the report has no figures
            robustness_figures(results)
    if out is None:
        return JobResult(summary={"report": text}, lines=[text.rstrip("\n")])
    with artefacts.atomic_path(out, overwrite) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return JobResult(summary={"out": str(out)}, lines=[f"wrote {out}"])
