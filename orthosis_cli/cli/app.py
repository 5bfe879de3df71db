"""The ``orthosis`` application: registers each verb's module."""

from __future__ import annotations

from typing import Annotated

import typer

from orthosis_cli import __version__
from orthosis_cli.cli import analyze, assemble, info, synthesize
from orthosis_cli.cli.options import GLOBAL

app = typer.Typer(
    name="orthosis",
    help="Identify, control, simulate and run a powered lower-limb orthosis (Laubscher et al. 2020).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"orthosis-cli {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Show the version and exit.")
    ] = False,
    debug: Annotated[bool, typer.Option("--debug", help="Show tracebacks for errors (all commands).")] = False,
) -> None:
    GLOBAL["debug"] = debug


app.command("assemble")(assemble.main)
app.command("analyze")(analyze.main)
app.command("info")(info.main)
app.command("synthesize")(synthesize.main)


def main() -> None:
    app()
