"""``orthosis savable``: the starts some torque history within the actuator limits stands up (the ceiling)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from orthosis_cli.cli.options import (
    ConfigOpt,
    DaskOpt,
    DebugOpt,
    JsonOpt,
    ModelOpt,
    ModelSetOpt,
    OutOpt,
    OverwriteOpt,
    PlotOpt,
    QuietOpt,
    ResumeOpt,
    SetOpt,
    WorkersOpt,
    cli_errors,
    finish,
    overrides,
    progress,
    shipped,
    silent,
)
from orthosis_cli.cli.progress import ProgressBar


def main(
    model: ModelOpt,
    out: OutOpt,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    model_set: ModelSetOpt = None,
    overwrite: OverwriteOpt = False,
    workers: WorkersOpt = None,
    dask: DaskOpt = None,
    shard: Annotated[
        Optional[str],
        typer.Option("--shard", metavar="K/N", help="Compute only slice K of N (K/N, 1-based) for a job array."),
    ] = None,
    resume: ResumeOpt = False,
    json_: JsonOpt = False,
    quiet: QuietOpt = False,
    plot: PlotOpt = None,
    confirm_with: Annotated[
        Optional[list[Path]],
        typer.Option(
            "--confirm-with",
            metavar="CONTROLLER",
            callback=lambda values: [shipped(v) for v in values] if values else values,
            help="A controller whose run from each infeasible start is another start for it (repeatable).",
        ),
    ] = None,
    debug: DebugOpt = False,
) -> None:
    """Trajectory optimisation of every balanced start of a grid: which could any controller stand up?"""
    with cli_errors(debug):
        from orthosis_cli.jobs import savable

        with ProgressBar("savable: chunks", quiet=quiet) as bar:
            res = savable.run(
                model,
                out,
                config,
                overrides(set_),
                overrides(model_set),
                workers=workers,
                dask=dask,
                shard=shard,
                plot=plot,
                resume=resume,
                overwrite=overwrite,
                notify=silent if quiet else progress,
                progress=bar.update,
                confirm_with=confirm_with or (),
            )
        finish(res, json_)
