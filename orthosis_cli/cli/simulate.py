"""``orthosis simulate``: crouch-to-stand in simulation from one initial condition (Sect. 4.1)."""

from __future__ import annotations

from typing import Annotated

import typer

from orthosis_cli.cli.options import (
    ConfigOpt,
    ControllerOpt,
    DebugOpt,
    JsonOpt,
    ModelOpt,
    ModelSetOpt,
    OutOpt,
    OverwriteOpt,
    PlotOpt,
    SetOpt,
    cli_errors,
    emit_json,
    overrides,
)


def main(
    model: ModelOpt,
    controller: ControllerOpt,
    out: OutOpt,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    model_set: ModelSetOpt = None,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    plot: PlotOpt = None,
    compare: Annotated[
        bool, typer.Option("--compare", help="With --plot: overlay the MBC's linearisation (Fig. 9, dashed).")
    ] = False,
    debug: DebugOpt = False,
) -> None:
    """Simulate the closed loop and write the trajectory with its metrics (settling, peak torque, ZMP)."""
    with cli_errors(debug):
        from orthosis_cli import artefacts
        from orthosis_cli.api import load_model
        from orthosis_cli.config import dump_yaml, load
        from orthosis_cli.control.controllers import make_controller, read_spec, spec_to_mapping
        from orthosis_cli.errors import ConfigError
        from orthosis_cli.sim.simulate import TRAJECTORY_KIND, SimulateConfig, simulate, write_trajectory

        cfg = load(SimulateConfig, config, overrides(set_))
        if compare and plot is None:
            raise ConfigError("--compare overlays the linearisation on the figure: it needs --plot")
        artefacts.check_outputs(overwrite, out, plot)
        if plot is not None:
            from orthosis_cli import plots

            plots.require()
        mo = overrides(model_set)
        m = load_model(model, mo)
        spec = read_spec(controller)
        traj = simulate(m, make_controller(spec, m), cfg)
        prov = artefacts.Provenance.for_inputs(
            TRAJECTORY_KIND,
            [model, controller, config],
            dump_yaml(cfg),
            model_sha256=m.digest(),
            model_overrides=mo,
            controller_spec=spec_to_mapping(spec),
        )
        write_trajectory(out, traj, prov, overwrite)
        if plot is not None:
            from orthosis_cli.plots import sim as plots_sim

            ref = None
            if compare:
                from dataclasses import replace

                from orthosis_cli.errors import ConfigError

                if spec.type != "mbc":
                    raise ConfigError(f"{controller}: --compare needs an mbc controller, got type {spec.type!r}")
                ref = simulate(m, make_controller(replace(spec, type="linearized-mbc"), m), cfg)
            plots_sim.trajectory_figure(traj, plot, compare=ref)
        d = traj.metrics.as_dict()
        if json_:
            emit_json(d)
            return
        for k, v in d.items():
            typer.echo(f"{k:>30} = {v}")
        typer.echo(f"wrote {out}" + (f" and {plot}" if plot is not None else ""))
