"""The future-work controllers of Sect. 6, with and without the foot spring."""

from __future__ import annotations

from pathlib import Path

from orthosis_cli.report import manifest
from orthosis_cli.report.common import TORQUE_LIMIT_NM, json_of, map_fractions, ms


def _variant_rows(out: Path, plant: str) -> list[str]:
    rows = []
    m = manifest.load(out)
    for name, label in m.variant_rows():
        sim = json_of(out, m.path(out, "variant_sim", plant=plant, name=name).stem)
        if sim is None:
            continue
        fr = map_fractions(m.path(out, "variant_grid", plant=plant, name=name))
        rob = json_of(out, m.path(out, "variant_robustness", plant=plant, name=name).stem)
        viable = "-" if fr is None else f"{100 * fr['viable']:.1f}% ({100 * fr['within']:.1f}%)"
        overall = "-" if rob is None else f"{100 * rob['overall_score']:.0f}%"
        an = json_of(out, m.path(out, "variant_analyze", plant=plant, name=name).stem)
        lin = "-" if an is None else ("stable" if an["stable"] else f"unstable ({an['eigenvalues'][-1][0]:+.2f}/s)")

        def num(v: float | None, unit: str) -> str:
            return "diverged" if v is None else f"{v:.2f} {unit}"

        fell = "fell" if sim["destabilised"] else ("yes" if sim["hyperextended"] else "no")
        rows.append(
            f"| {label} | {ms(sim['settling_time_s'])} | "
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
        f"viable, default grid (within {TORQUE_LIMIT_NM:g} Nm) | robustness overall | linearised loop |",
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
    m = manifest.load(out)
    rig = {c: json_of(out, m.path(out, "variant_rig", name=c).stem) for c in ("paper_mbc", "mbc_integral")}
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
        d = json_of(out, f"nofoot_synth_{t}") if rc == 0 else None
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
