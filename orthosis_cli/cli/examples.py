"""``orthosis examples``: the shipped configs and datasets copied out for editing."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from orthosis_cli.cli.options import DebugOpt, JsonOpt, OverwriteOpt, cli_errors, finish


def main(
    dest: Annotated[Path, typer.Argument(help="Folder to copy configs/ and datasets/ into (created if missing).")],
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Copy the paper's model, gains, command and rig configs and the identification datasets out for editing.

    The same files are reachable without copying as paper:NAME, rig:NAME, identify:NAME and datasets:NAME.
    """
    with cli_errors(debug):
        from orthosis_cli.jobs import examples

        finish(examples.run(dest, overwrite), json_)
