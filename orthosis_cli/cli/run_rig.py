"""``orthosis run-rig``: drive the virtual (or a real) orthosis over CAN through one experiment."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from orthosis_cli.cli.options import (
    BitrateOpt,
    BusOptionOpt,
    ChannelOpt,
    ConfigOpt,
    DebugOpt,
    InterfaceOpt,
    JsonOpt,
    ModelOpt,
    OutOpt,
    OverwriteOpt,
    PlotOpt,
    SetOpt,
    TransportOpt,
    cli_errors,
    finish,
    overrides,
    progress,
    shipped,
)

ExperimentOpt = Annotated[
    str,
    typer.Option("--experiment", "-e", help="crouch-to-stand | ankle-load | shank-release | thigh-torso-excitation."),
]
TruthOpt = Annotated[
    Optional[Path],
    typer.Option(
        "--truth", callback=shipped, help="Device ground truth YAML (configs/rig/truth.yaml); --set truth.KEY=V."
    ),
]


def main(
    model: ModelOpt,
    experiment: ExperimentOpt,
    out: OutOpt,
    controller: Annotated[
        Optional[Path],
        typer.Option("--controller", callback=shipped, help="Controller gains artefact (crouch-to-stand)."),
    ] = None,
    transport: TransportOpt = None,
    interface: InterfaceOpt = None,
    channel: ChannelOpt = None,
    bitrate: BitrateOpt = None,
    bus_option: BusOptionOpt = None,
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
        from orthosis_cli.jobs import run_rig

        res = run_rig.run(
            model,
            experiment,
            out,
            controller,
            transport=transport.value if transport is not None else None,
            interface=interface,
            channel=channel,
            bitrate=bitrate,
            bus_options=overrides(bus_option),
            config=config,
            truth=truth,
            sets=overrides(set_),
            seed=seed,
            plot=plot,
            overwrite=overwrite,
            notify=progress,
        )
        finish(res, json_)
