"""``orthosis identify-thigh-torso``: Eq. 10 from the excitation experiment (Sect. 2.5, Table 5)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from orthosis_cli.cli.options import (
    ConfigOpt,
    DebugOpt,
    JsonOpt,
    OutOpt,
    OverwriteOpt,
    PlotOpt,
    SetOpt,
    cli_errors,
    overrides,
    progress,
    report_estimates,
)

DataOpt = Annotated[
    Path,
    typer.Option(
        "--data", "-d", help="thigh-torso-excitation dataset (HDF5) or CSV t_s,thigh_rad,hip_rad,knee_torque_nm,..."
    ),
]


def main(
    data: DataOpt,
    out: OutOpt,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    plot: PlotOpt = None,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Identify the thigh-torso double pendulum (Eq. 10: inertia, friction, bias) by linear regression."""
    with cli_errors(debug):
        from orthosis_cli import artefacts
        from orthosis_cli.config import dump_yaml, load
        from orthosis_cli.identify import thigh_torso
        from orthosis_cli.identify.data import read_thigh_torso
        from orthosis_cli.identify.params import PARAM_KINDS, ThighTorsoParams

        cfg = load(thigh_torso.ThighTorsoIdentConfig, config, overrides(set_))
        artefacts.check_outputs(overwrite, out, plot)
        d = read_thigh_torso(data, max_angle_span_rad=cfg.max_angle_span_rad, min_samples=cfg.min_samples)
        progress(f"regressing Eq. 10 on {d.t.size} samples of {data}")
        res = thigh_torso.identify(d, cfg)
        prov = artefacts.Provenance.for_inputs(PARAM_KINDS[ThighTorsoParams], [data, config], dump_yaml(cfg))
        thigh_torso.write(out, res, prov, overwrite, cfg.smoothing_p)
        if plot is not None:
            from orthosis_cli.plots.identify import thigh_torso_figure

            thigh_torso_figure(res, plot, overwrite)
        s = thigh_torso.summary(res)
        if not report_estimates(out, s, json_):
            typer.echo(
                f"RMS torque error knee {s['rms_nm']['knee']:.3f} Nm, hip {s['rms_nm']['hip']:.3f} Nm; "
                f"condition number {s['condition_number']:.3g} (unit-norm columns {s['condition_number_scaled']:.3g})"
            )
            typer.echo(f"wrote {out}")
