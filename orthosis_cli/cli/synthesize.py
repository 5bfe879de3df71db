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
    SeedOpt,
    SetOpt,
    WorkersOpt,
    cli_errors,
    finish,
    overrides,
)
from orthosis_cli.cli.progress import ProgressBar

TypeOpt = Annotated[
    Literal["mbc", "lqr"], typer.Option("--type", "-t", help="mbc (Eq. 15, annealing) or lqr (Eq. 24, quasi-Newton).")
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
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Gains minimising Eq. 18-19 from many feasible starts; writes every start and the chosen gains."""
    with cli_errors(debug):
        from orthosis_cli.jobs import synthesize

        with ProgressBar("synthesize", {"best J": "-"}) as bar:

            def on_start(done: int, total: int, best: float) -> None:
                bar.update(done, total, **{"best J": f"{best:.4g}"})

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
                overwrite=overwrite,
                progress=on_start,
            )
        finish(res, json_)
