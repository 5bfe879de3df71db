"""``orthosis info``: kind, schema version, provenance and contents of any artefact."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from orthosis_cli.cli.options import DebugOpt, JsonOpt, cli_errors, finish, shipped


def main(
    file: Annotated[
        Path, typer.Argument(callback=shipped, help="Any orthosis-cli artefact (HDF5 or YAML), or paper:NAME.")
    ],
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Show what an artefact is, where it came from and what it holds."""
    with cli_errors(debug):
        from orthosis_cli.jobs import info

        finish(info.run(file), json_)
