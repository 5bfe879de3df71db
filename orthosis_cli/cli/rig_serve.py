"""``orthosis rig-serve``: run the virtual orthosis as its own process behind an emulated SLCAN adapter."""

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
    ExperimentOpt,
    InterfaceOpt,
    OverwriteOpt,
    SetOpt,
    choices,
    cli_errors,
    overrides,
    shipped,
)


def main(
    experiment: ExperimentOpt,
    model: Annotated[
        Optional[Path],
        typer.Option("--model", "-m", callback=shipped, help="Model for the device (unless the truth file has one)."),
    ] = None,
    config: ConfigOpt = None,
    truth: Annotated[
        Optional[Path], typer.Option("--truth", callback=shipped, help="Device ground truth YAML.")
    ] = None,
    set_: SetOpt = None,
    seed: Annotated[Optional[int], typer.Option("--seed", help="Random seed (overrides the config).")] = None,
    transport: Annotated[
        Optional[str],
        typer.Option(
            "--transport",
            help="slcan: an emulated adapter on a pty (the default); socketcan: a CAN interface.",
            **choices(("slcan", "socketcan")),
        ),
    ] = None,
    interface: InterfaceOpt = None,
    channel: ChannelOpt = None,
    bitrate: BitrateOpt = None,
    bus_option: BusOptionOpt = None,
    truth_out: Annotated[
        Optional[Path], typer.Option("--truth-out", help="Stream the device's ground truth to this HDF5 file.")
    ] = None,
    overwrite: OverwriteOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Serve the device until SIGTERM/SIGINT.  Line 1 of stdout is JSON with the pty path (or bus); then events.

    With --interface the device sits on that python-can bus itself (e.g. a second adapter on the same wire).
    """
    with cli_errors(debug):
        from orthosis_cli.jobs.serve import serve

        serve(
            experiment,
            model,
            config=config,
            truth_path=truth,
            sets=overrides(set_),
            seed=seed,
            transport=transport,
            interface=interface,
            channel=channel,
            bitrate=bitrate,
            bus_options=overrides(bus_option),
            truth_out=truth_out,
            overwrite=overwrite,
        )
