"""``orthosis analyze``: the closed-loop linearisation about upright (Sect. 3.1, Appendix 2)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from orthosis_cli.config import load
from orthosis_cli.control.analysis import AnalyzeConfig, analyze
from orthosis_cli.control.controllers import load_controller, model_mismatch
from orthosis_cli.jobs import JobResult
from orthosis_cli.model.io import load_model


def run(model: Path, controller: Path, config: Path | None = None, sets: Sequence[str] = ()) -> JobResult:
    """State matrix, eigenvalues, P and D (Eq. 20), J (Eq. 18-19), stability and Appendix 1's ratios.

    Parameters
    ----------
    model : Path
        The model artefact.
    controller : Path
        The controller artefact.
    config : Path, optional
        The analyze config (``friction_mode``, objective weights).
    sets : sequence of str
        ``--set`` overrides of the config.
    """
    cfg = load(AnalyzeConfig, config, sets)
    m = load_model(model)
    law = load_controller(controller, m)
    res = analyze(m, law, cfg)
    with np.printoptions(precision=4, suppress=True, linewidth=120):
        lines = [f"friction mode: {res.friction_mode}", "A =", str(res.A), "eigenvalues:"]
        lines += [f"  {z.real: .4f} {z.imag:+.4f}i" for z in sorted(res.eigenvalues, key=lambda z: (z.real, z.imag))]
        lines += [f"P = dK/dq (Nm/rad) =\n{res.P}", f"D = dK/dqdot (Nm s/rad) =\n{res.D}"]
    t = res.terms
    r2, r3 = res.nullspace_ratios
    lines += [
        f"J = {t.J:.4f}  (real {t.real_term:.4f}, imag {t.imag_term:.4f}, penalty {t.penalty:.4g})",
        f"null-space velocity ratios (Appendix 1): qd2/qd1 = {r2:.4f}, qd3/qd1 = {r3:.4f}",
        "stable" if res.stable else "UNSTABLE",
    ]
    summary = res.as_dict()
    notes = [w] if (w := model_mismatch(controller, m)) else []
    horizon = getattr(law, "horizon_s", None)
    if horizon is not None:  # a time-varying law: upright is where it ends, not where it runs
        summary["linearised_law"] = f"the upright LQR after the plan's {horizon:g} s"
        notes.append(f"note: a tracked plan: this is the upright LQR that takes over after its {horizon:g} s")
    if getattr(law, "period_s", None) is not None:  # a sampled law (the MPC): its terminal cost's LQR
        summary["linearised_law"] = "the upright LQR of the MPC's terminal cost"
        notes.append("note: an MPC re-plans each period; this is the upright LQR whose cost-to-go ends its horizon")
    return JobResult(summary=summary, lines=lines, notes=notes)
