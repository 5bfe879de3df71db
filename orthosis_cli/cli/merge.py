"""``orthosis merge``: combine viability shards (``--shard K/N``) into one map."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from orthosis_cli.cli.options import DebugOpt, JsonOpt, OutOpt, OverwriteOpt, PlotOpt, cli_errors, emit_json


def main(
    shards: Annotated[list[Path], typer.Argument(help="Shard files written by viability --shard K/N.")],
    out: OutOpt,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    plot: PlotOpt = None,
    debug: DebugOpt = False,
) -> None:
    """Merge shards of one viability map; refuses shards of different grids, configs, models or controllers."""
    with cli_errors(debug):
        from orthosis_cli import artefacts
        from orthosis_cli.sim import viability_store as vs

        artefacts.check_outputs(overwrite, out, plot)
        prov = artefacts.Provenance.for_inputs(artefacts.VIABILITY_KIND, list(shards))
        res = vs.merge(shards, out, prov, overwrite)
        if plot is not None:
            from orthosis_cli.plots import sim as plots_sim

            plots_sim.viability_figure(vs.read_map(out), plot)
        if json_:
            emit_json({"out": str(out), "fractions": res.fractions})
            return
        for k, v in res.fractions.items():
            typer.echo(f"{k:>20} {100 * v:6.1f} %")
        typer.echo(f"wrote {out}")
