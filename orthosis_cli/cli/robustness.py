"""``orthosis robustness``: how a controller holds up under model error, noise, delay and pushes."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from orthosis_cli.cli.options import (
    ConfigOpt,
    ControllerOpt,
    DaskOpt,
    DebugOpt,
    JsonOpt,
    ModelOpt,
    ModelSetOpt,
    OutOpt,
    OverwriteOpt,
    PlotOpt,
    QuietOpt,
    SeedOpt,
    SetOpt,
    WorkersOpt,
    cli_errors,
    finish,
    overrides,
)
from orthosis_cli.cli.progress import ProgressBar


def main(
    model: ModelOpt,
    controller: ControllerOpt,
    out: OutOpt,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    model_set: ModelSetOpt = None,
    seed: SeedOpt = 0,
    ankle: Annotated[Optional[Path], typer.Option("--ankle", help="identify-ankle artefact (criterion 2).")] = None,
    shank: Annotated[Optional[Path], typer.Option("--shank", help="identify-shank artefact (criterion 2).")] = None,
    thigh_torso: Annotated[
        Optional[Path], typer.Option("--thigh-torso", help="identify-thigh-torso artefact (criterion 2).")
    ] = None,
    robust_map: Annotated[
        bool, typer.Option("--map", help="Also map P(viable) per cell over the model draws of criterion 2.")
    ] = False,
    shard: Annotated[
        Optional[str],
        typer.Option("--shard", metavar="K/N", help="Compute only slice K of N (K/N, 1-based) for a job array."),
    ] = None,
    workers: WorkersOpt = None,
    dask: DaskOpt = None,
    plot: PlotOpt = None,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    quiet: QuietOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Score a controller under model error, identified uncertainty, noise, lag, delay, pushes and saturation."""
    with cli_errors(debug):
        from orthosis_cli.jobs import robustness

        with ProgressBar("robustness: chunks", quiet=quiet) as bar:
            res = robustness.run(
                model,
                controller,
                out,
                config,
                overrides(set_),
                overrides(model_set),
                seed=seed,
                ankle=ankle,
                shank=shank,
                thigh_torso=thigh_torso,
                robust_map=robust_map,
                shard=shard,
                workers=workers,
                dask=dask,
                plot=plot,
                overwrite=overwrite,
                progress=bar.update,
            )
        finish(res, json_)
