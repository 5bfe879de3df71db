"""``orthosis report``: the reproduction report of a results folder, as Markdown."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from orthosis_cli.cli.options import DebugOpt, JsonOpt, OptOutOpt, OverwriteOpt, cli_errors, finish


def main(
    results: Annotated[Path, typer.Argument(help="The folder make reproduce wrote (results/).")],
    out: OptOutOpt = None,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Every figure the tool produced beside the paper's; to stdout, or to --out (a .md file)."""
    with cli_errors(debug):
        from orthosis_cli.jobs import report

        finish(report.run(results, out, overwrite), json_)
