"""``orthosis identify-shank``: Eq. 9 from release responses (Sect. 2.4, Table 4)."""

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
        help="shank-release dataset (HDF5) or CSV trial,t_s,angle_rad[,release_time_s].",
    ),
]
AnkleOpt = Annotated[
    Path,
    typer.Option(
        "--ankle", callback=shipped, help="Ankle stiffness (identify-ankle output or Table 3 YAML): the input of Eq. 9."
    ),
]


def main(
    data: DataOpt,
    ankle: AnkleOpt,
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
    """Identify the shank pendulum (Eq. 9: m1 x1, inertia, ankle damping, q_r) by linear regression."""
    with cli_errors(debug):
        from orthosis_cli.jobs.identify import CsvOptions, identify_shank

        res = identify_shank(
            data,
            ankle,
            out,
            config,
            overrides(set_),
            plot,
            overwrite,
            notify=progress,
            csv=CsvOptions(columns, units, delimiter),
        )
        finish(res, json_)
