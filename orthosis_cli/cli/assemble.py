"""``orthosis assemble``: Eq. 11, the model from the three parameter sets."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from orthosis_cli.cli.options import (
    ConfigOpt,
    DebugOpt,
    JsonOpt,
    OutOpt,
    OverwriteOpt,
    SetOpt,
    cli_errors,
    finish,
    overrides,
    shipped,
)


def main(
    shank: Annotated[
        Path,
        typer.Option("--shank", callback=shipped, help="Shank parameters (identify-shank output or Table 4 YAML)."),
    ],
    thigh_torso: Annotated[
        Path,
        typer.Option(
            "--thigh-torso",
            callback=shipped,
            help="Thigh-torso parameters (identify-thigh-torso output or Table 5 YAML).",
        ),
    ],
    ankle: Annotated[
        Path, typer.Option("--ankle", callback=shipped, help="Ankle stiffness (identify-ankle output or Table 3 YAML).")
    ],
    out: OutOpt,
    name: Annotated[
        str, typer.Option("--name", help="The model's name, shown in plot titles and the report (config: name).")
    ] = "",
    description: Annotated[
        str, typer.Option("--description", help="What the model describes (config: description).")
    ] = "",
    config: ConfigOpt = None,
    set_: SetOpt = None,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Combine shank, thigh-torso and ankle parameters into the triple-pendulum model (Eq. 11, Table 6)."""
    with cli_errors(debug):
        from orthosis_cli.jobs import assemble

        res = assemble.run(
            shank, thigh_torso, ankle, out, config, overrides(set_), overwrite, name=name, description=description
        )
        finish(res, json_)
