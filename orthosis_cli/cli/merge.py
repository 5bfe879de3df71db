"""``orthosis merge``: combine viability shards (``--shard K/N``) into one map."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from orthosis_cli.cli.options import DebugOpt, JsonOpt, OutOpt, OverwriteOpt, PlotOpt, cli_errors, finish


def main(
    shards: Annotated[
        list[Path], typer.Argument(help="Shard files written by viability, robustness or savable --shard K/N.")
    ],
    out: OutOpt,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    plot: PlotOpt = None,
    debug: DebugOpt = False,
) -> None:
    """Merge the shards of one viability map, robustness run or savable map; refuses shards of different runs."""
    with cli_errors(debug):
        from orthosis_cli.jobs import merge

        finish(merge.run(shards, out, plot, overwrite), json_)
