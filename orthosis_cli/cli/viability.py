"""``orthosis viability``: the region of viability over balanced initial conditions (Sect. 4.2)."""

from __future__ import annotations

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
    SetOpt,
    WorkersOpt,
    cli_errors,
    emit_json,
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
    overwrite: OverwriteOpt = False,
    workers: WorkersOpt = None,
    dask: DaskOpt = None,
    shard: Annotated[
        Optional[str], typer.Option("--shard", help="Compute only slice K of N (K/N, 1-based) for a job array.")
    ] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Continue an interrupted run from OUT.partial.h5.")] = False,
    json_: JsonOpt = False,
    plot: PlotOpt = None,
    debug: DebugOpt = False,
) -> None:
    """Simulate every balanced initial condition of a knee x hip grid and classify it (Figs. 11-12)."""
    with cli_errors(debug):
        from orthosis_cli import artefacts
        from orthosis_cli.api import load_model
        from orthosis_cli.config import dump_yaml, load
        from orthosis_cli.control.controllers import make_controller, read_spec, spec_to_mapping
        from orthosis_cli.parallel import make_executor
        from orthosis_cli.sim import viability as vb
        from orthosis_cli.sim import viability_store as vs

        cfg = load(vb.ViabilityConfig, config, overrides(set_))
        sh = vs.parse_shard(shard)
        mo = overrides(model_set)
        m = load_model(model, mo)
        spec = read_spec(controller)
        ctl = make_controller(spec, m)
        spec_yaml = dump_yaml(spec_to_mapping(spec))
        prov = artefacts.Provenance.for_inputs(
            artefacts.VIABILITY_KIND,
            [model, controller, config],
            dump_yaml(cfg),
            model_overrides=mo,
            controller_spec=spec_to_mapping(spec),
        )
        artefacts.check_outputs(overwrite, out, plot)  # before connecting to workers or a cluster
        if resume and not vs.partial_path(out).exists():
            typer.echo(f"note: --resume: no {vs.partial_path(out)} to continue; starting a fresh run", err=True)
        if plot is not None:
            from orthosis_cli import plots

            plots.require()
        with make_executor(workers, dask) as ex, ProgressBar("chunks") as bar:
            res = vs.run(
                m,
                ctl,
                cfg,
                out,
                prov,
                controller_yaml=spec_yaml,
                executor=ex,
                shard=sh,
                resume=resume,
                overwrite=overwrite,
                progress=bar.update,
            )
        if plot is not None:
            if sh == (1, 1):
                from orthosis_cli.plots import sim as plots_sim

                plots_sim.viability_figure(vs.read_map(out), plot, title=ctl.name)
            else:
                typer.echo("note: --plot skipped for a shard; use `orthosis merge ... --plot`", err=True)
        if json_:
            emit_json({"out": str(out), "shard": f"{sh[0]}/{sh[1]}", "fractions": res.fractions})
            return
        for k, v in res.fractions.items():
            typer.echo(f"{k:>20} {100 * v:6.1f} %")
        typer.echo(f"wrote {out}")
