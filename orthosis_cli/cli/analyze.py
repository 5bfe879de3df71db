"""``orthosis analyze``: the closed-loop linearisation about upright (Sect. 3.1, Appendix 2)."""

from __future__ import annotations

import typer

from orthosis_cli.cli.options import (
    ConfigOpt,
    ControllerOpt,
    DebugOpt,
    JsonOpt,
    ModelOpt,
    SetOpt,
    cli_errors,
    emit_json,
    overrides,
)


def main(
    model: ModelOpt,
    controller: ControllerOpt,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """State matrix, eigenvalues, P and D (Eq. 20), objective J (Eq. 18-19) and stability."""
    with cli_errors(debug):
        import numpy as np

        from orthosis_cli.api import load_model
        from orthosis_cli.config import load
        from orthosis_cli.control.analysis import AnalyzeConfig, analyze
        from orthosis_cli.control.controllers import load_controller

        cfg = load(AnalyzeConfig, config, overrides(set_))
        m = load_model(model)
        res = analyze(m, load_controller(controller, m), cfg)
        if json_:
            emit_json(res.as_dict())
            return
        np.set_printoptions(precision=4, suppress=True, linewidth=120)
        typer.echo(f"friction mode: {res.friction_mode}")
        typer.echo("A =")
        typer.echo(str(res.A))
        typer.echo("eigenvalues:")
        for z in sorted(res.eigenvalues, key=lambda z: (z.real, z.imag)):
            typer.echo(f"  {z.real: .4f} {z.imag:+.4f}i")
        typer.echo(f"P = dK/dq (Nm/rad) =\n{res.P}")
        typer.echo(f"D = dK/dqdot (Nm s/rad) =\n{res.D}")
        t = res.terms
        typer.echo(f"J = {t.J:.4f}  (real {t.real_term:.4f}, imag {t.imag_term:.4f}, penalty {t.penalty:.4g})")
        r2, r3 = res.nullspace_ratios
        typer.echo(f"null-space velocity ratios (Appendix 1): qd2/qd1 = {r2:.4f}, qd3/qd1 = {r3:.4f}")
        typer.echo("stable" if res.stable else "UNSTABLE")
