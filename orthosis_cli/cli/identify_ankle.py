"""``orthosis identify-ankle``: Eq. 8 from moment-displacement data (Sect. 2.3, Table 3)."""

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
    Path, typer.Option("--data", "-d", callback=shipped, help="ankle-load dataset (HDF5) or CSV moment_nm,angle_rad.")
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
    """Fit the ankle stiffness model (Eq. 8, six parameters) by nonlinear least squares."""
    with cli_errors(debug):
        from orthosis_cli.jobs.identify import CsvOptions, identify_ankle

        res = identify_ankle(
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
