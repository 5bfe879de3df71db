"""``orthosis identify-shank``: Eq. 9 from release responses (Sect. 2.4, Table 4)."""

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
    Path, typer.Option("--data", "-d", help="shank-release dataset (HDF5) or CSV trial,t_s,angle_rad[,release_time_s].")
]
AnkleOpt = Annotated[
    Path, typer.Option("--ankle", help="Ankle stiffness (identify-ankle output or Table 3 YAML): the input of Eq. 9.")
]


def main(
    data: DataOpt,
    ankle: AnkleOpt,
    out: OutOpt,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    plot: PlotOpt = None,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Identify the shank pendulum (Eq. 9: m1 x1, inertia, ankle damping, q_r) by linear regression."""
    with cli_errors(debug):
        from orthosis_cli import artefacts
        from orthosis_cli.config import dump_yaml, load
        from orthosis_cli.identify import shank
        from orthosis_cli.identify.data import read_shank
        from orthosis_cli.identify.params import PARAM_KINDS, AnkleParams, ShankParams, read_params

        cfg = load(shank.ShankIdentConfig, config, overrides(set_))
        artefacts.check_outputs(overwrite, out, plot)
        ankle_params = read_params(AnkleParams, ankle)
        d = read_shank(data, max_angle_span_rad=cfg.max_angle_span_rad, min_samples=cfg.min_samples)
        progress(f"regressing Eq. 9 on {len(d.trials)} release trial(s) of {data}")
        res = shank.identify(d, ankle_params, cfg)
        prov = artefacts.Provenance.for_inputs(PARAM_KINDS[ShankParams], [data, ankle, config], dump_yaml(cfg))
        shank.write(out, res, prov, overwrite, cfg.smoothing_p)
        if plot is not None:
            from orthosis_cli.plots.identify import shank_figure

            shank_figure(res, plot, overwrite)
        s = shank.summary(res)
        if not report_estimates(out, s, json_):
            held = " (m1 x1 held from the config)" if s["mass_moment_held"] else ""
            typer.echo(
                f"q_r - pi/2 = {s['damping_threshold_rad']:.4g} rad; RMS moment error {s['rms_nm']:.4f} Nm{held}"
            )
            typer.echo(f"wrote {out}")
