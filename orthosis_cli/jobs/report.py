"""``orthosis report RESULTS_DIR``: the reproduction report as Markdown.

Every number printed here is read from the artefacts that ``make reproduce``
wrote, or computed by the model code; none is typed in.  The paper's values
appear beside them for comparison only.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from orthosis_cli import artefacts
from orthosis_cli.control.controllers import mbc_basis
from orthosis_cli.control.linearize import nullspace_ratios
from orthosis_cli.errors import InputNotFoundError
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
    lines = ["## Model (Eq. 11, Table 6)", "", "| parameter | assembled |", "| --- | --- |"]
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
    if out is None:
        return JobResult(summary={"report": text}, lines=[text.rstrip("\n")])
    with artefacts.atomic_path(out, overwrite) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return JobResult(summary={"out": str(out)}, lines=[f"wrote {out}"])
