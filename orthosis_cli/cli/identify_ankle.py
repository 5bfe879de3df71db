"""``orthosis identify-ankle``: Eq. 8 from moment-displacement data (Sect. 2.3, Table 3)."""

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

DataOpt = Annotated[Path, typer.Option("--data", "-d", help="ankle-load dataset (HDF5) or CSV moment_nm,angle_rad.")]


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
    """Fit the ankle stiffness model (Eq. 8, six parameters) by nonlinear least squares."""
    with cli_errors(debug):
        from orthosis_cli import artefacts
        from orthosis_cli.config import dump_yaml, load
        from orthosis_cli.identify import ankle
        from orthosis_cli.identify.data import read_ankle
        from orthosis_cli.identify.params import PARAM_KINDS, AnkleParams

        cfg = load(ankle.AnkleIdentConfig, config, overrides(set_))
        artefacts.check_outputs(overwrite, out, plot)
        d = read_ankle(data, max_angle_span_rad=cfg.max_angle_span_rad, min_points=cfg.min_points)
        progress(f"fitting Eq. 8 to {d.angle.size} points of {data}")
        res = ankle.identify(d, cfg)
        prov = artefacts.Provenance.for_inputs(PARAM_KINDS[AnkleParams], [data, config], dump_yaml(cfg))
        ankle.write(out, res, prov, overwrite)
        if plot is not None:
            from orthosis_cli.plots.identify import ankle_figure

            ankle_figure(res, plot, overwrite)
        s = ankle.summary(res)
        if not report_estimates(out, s, json_):
            typer.echo(f"RMS moment error {s['rms_nm']:.4f} Nm; wrote {out}")
