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
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Fit the ankle stiffness model (Eq. 8, six parameters) by nonlinear least squares."""
    with cli_errors(debug):
        from orthosis_cli.jobs.identify import identify_ankle

        res = identify_ankle(data, out, config, overrides(set_), plot, overwrite, notify=progress)
        finish(res, json_)
