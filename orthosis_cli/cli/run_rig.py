"""``orthosis run-rig``: drive the virtual (or a real) orthosis over CAN through one experiment."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from orthosis_cli.cli.options import (
    ConfigOpt,
    DebugOpt,
    JsonOpt,
    ModelOpt,
    OutOpt,
    OverwriteOpt,
    PlotOpt,
    SetOpt,
    cli_errors,
    emit_json,
    overrides,
    progress,
)

ExperimentOpt = Annotated[
    str,
    typer.Option("--experiment", "-e", help="crouch-to-stand | ankle-load | shank-release | thigh-torso-excitation."),
]
TruthOpt = Annotated[
    Optional[Path],
    typer.Option("--truth", help="Device ground truth YAML (configs/rig/truth.yaml); --set truth.KEY=V."),
]


def main(
    model: ModelOpt,
    experiment: ExperimentOpt,
    out: OutOpt,
    controller: Annotated[
        Optional[Path], typer.Option("--controller", help="Controller gains artefact (crouch-to-stand).")
    ] = None,
    transport: Annotated[str, typer.Option("--transport", "-t", help="virtual | slcan | socketcan.")] = "virtual",
    channel: Annotated[
        Optional[str], typer.Option("--channel", help="slcan serial port / rig-serve pty, or socketcan interface.")
    ] = None,
    bitrate: Annotated[int, typer.Option("--bitrate", help="CAN bit rate (slcan).")] = 1_000_000,
    config: ConfigOpt = None,
    truth: TruthOpt = None,
    set_: SetOpt = None,
    seed: Annotated[Optional[int], typer.Option("--seed", help="Random seed (overrides the config).")] = None,
    plot: PlotOpt = None,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Run an experiment on the rig; write the run (or dataset) HDF5 and a CAN trace with the same stem.

    --plot draws Fig. 13/14 (crouch-to-stand) or Fig. 4/5/7 (the identification datasets).
    """
    with cli_errors(debug):
        from orthosis_cli import artefacts
        from orthosis_cli.api import load_model
        from orthosis_cli.control.controllers import load_controller
        from orthosis_cli.errors import RigError
        from orthosis_cli.rig.cliutil import check_choice, load_rig_configs
        from orthosis_cli.rig.experiments import EXPERIMENTS
        from orthosis_cli.rig.run import RigRunSpec, run_rig
        from orthosis_cli.rig.transports import TRANSPORTS

        check_choice("--experiment", experiment, EXPERIMENTS)
        check_choice("--transport", transport, TRANSPORTS)
        cfg, tr = load_rig_configs(config, truth, overrides(set_), seed)
        artefacts.check_outputs(overwrite, out, plot)
        m = load_model(model)
        ctrl = load_controller(controller, m) if controller is not None else None
        spec = RigRunSpec(experiment=experiment, transport=transport, channel=channel, bitrate=bitrate)  # type: ignore[arg-type]
        summary = run_rig(
            m,
            ctrl,
            spec,
            cfg,
            tr,
            out,
            overwrite=overwrite,
            inputs=(model, controller, config, truth),
            progress=progress,
        )
        if plot is not None:
            from orthosis_cli.plots.rig import plot_dataset, plot_run

            drawn = plot_run(out, m, plot) if experiment == "crouch-to-stand" else plot_dataset(out, plot)
            summary["plot"] = str(drawn)
        faulted = summary.get("faults") or []
        if json_:
            emit_json(summary)
        else:
            typer.echo(f"wrote {out}" + (f" and {summary['trace']}" if "trace" in summary else ""))
            dev = summary.get("device")
            if dev:
                typer.echo(
                    f"device: {dev['ticks']} periods, state {summary['device_state']}, "
                    f"missed command periods {dev['missed_command_periods']}, "
                    f"deadline misses {dev['deadline_misses']} ({100 * dev['deadline_miss_rate']:.2f}%)"
                )
            met = summary.get("metrics", {}).get("truth_left") or summary.get("metrics", {}).get("host_left")
            if met:
                typer.echo(
                    f"peak torque {met['peak_torque_nm']:.2f} Nm, ZMP [{1000 * met['zmp_min_m']:.0f}, "
                    f"{1000 * met['zmp_max_m']:.0f}] mm, hyperextension {met['peak_knee_hyperextension_deg']:.2f} deg"
                )
        if faulted:
            # the run and its data are complete, but a script must be able to tell that the device faulted
            what = "; ".join(f"{','.join(f['faults']) or 'fault'} at {f['t_s']:.3f} s" for f in faulted)
            typer.echo(f"run-rig: the device faulted ({what}); {out} holds the run", err=True)
            raise typer.Exit(RigError.exit_code)
