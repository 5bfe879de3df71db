"""``orthosis identify-thigh-torso``: Eq. 10 from the excitation experiment (Sect. 2.5, Table 5)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from orthosis_cli.cli.options import (
    ColumnsOpt,
    ConfigOpt,
    DebugOpt,
    DelimiterOpt,
    JsonOpt,
    OutOpt,
    OverwriteOpt,
    PlotOpt,
    SetOpt,
    UnitsOpt,
    cli_errors,
    finish,
    overrides,
    progress,
    shipped,
)

DataOpt = Annotated[
    Path,
    typer.Option(
        "--data",
        "-d",
        callback=shipped,
        help="thigh-torso-excitation dataset (HDF5) or CSV t_s,thigh_rad,hip_rad,knee_torque_nm,...",
    ),
]


def main(
    data: DataOpt,
    out: OutOpt,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    plot: PlotOpt = None,
    columns: ColumnsOpt = None,
    units: UnitsOpt = None,
    delimiter: DelimiterOpt = None,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Identify the thigh-torso double pendulum (Eq. 10: inertia, friction, bias) by linear regression."""
    with cli_errors(debug):
        from orthosis_cli.jobs.identify import CsvOptions, identify_thigh_torso

        res = identify_thigh_torso(
            data,
            out,
            config,
            overrides(set_),
            plot,
            overwrite,
            notify=progress,
            csv=CsvOptions(columns, units, delimiter),
        )
        finish(res, json_)
