"""``orthosis synthesize``: MBC or LQR gains by closed-loop pole placement (Sect. 3.1, 4.1)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Optional

import typer

from orthosis_cli.cli.options import (
    ConfigOpt,
    DaskOpt,
    DebugOpt,
    JsonOpt,
    ModelOpt,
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
    progress,
    shipped,
    silent,
)
from orthosis_cli.cli.progress import ProgressBar

TypeOpt = Annotated[
    Literal["mbc", "lqr", "linear"],
    typer.Option(
        "--type",
        "-t",
        help="mbc (Eq. 15), lqr (Eq. 24 weights) or, with --objective viability, linear (P and D directly).",
    ),
]
ObjectiveOpt = Annotated[
    Optional[str],
    typer.Option(
        "--objective",
        help="pole-placement (Eq. 18-19 on the linearised loop; the default) or viability (CMA-ES on the "
        "nonlinear, torque-limited plant). Default: the config's objective.",
    ),
]
StartOpt = Annotated[
    Optional[Path],
    typer.Option(
        "--start",
        callback=shipped,
        help="Viability design: start from these gains (or a synthesis artefact's LQR weights).",
    ),
]
YamlOutOpt = Annotated[
    Optional[Path],
    typer.Option("--yaml-out", help="YAML copy of the chosen gains (default: --out with the suffix .yaml)."),
]


def main(
    model: ModelOpt,
    type_: TypeOpt,
    out: OutOpt,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    seed: SeedOpt = 0,
    workers: WorkersOpt = None,
    dask: DaskOpt = None,
    yaml_out: YamlOutOpt = None,
    objective: ObjectiveOpt = None,
    start: StartOpt = None,
    plot: PlotOpt = None,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    quiet: QuietOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Gains by pole placement (Eq. 18-19, many starts) or designed on the nonlinear plant (--objective viability)."""
    with cli_errors(debug):
        from orthosis_cli.jobs import synthesize

        with ProgressBar("synthesize", {"best": "-"}, quiet=quiet) as bar:

            def on_start(done: int, total: int, best: float) -> None:
                bar.update(done, total, best=f"J {best:.4g}")

            def on_generation(stage: str, generation: int, best: float, sigma: float) -> None:
                bar.update(generation, None, best=f"{stage}: score {best:.4f}, sigma {sigma:.3g}")

            res = synthesize.run(
                model,
                type_,
                out,
                config,
                overrides(set_),
                seed=seed,
                workers=workers,
                dask=dask,
                yaml_out=yaml_out,
                objective=objective,
                start=start,
                plot=plot,
                overwrite=overwrite,
                progress=on_start,
                design_progress=on_generation,
                notify=silent if quiet else progress,
            )
        finish(res, json_)
