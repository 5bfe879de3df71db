"""``orthosis info``: kind, schema version, provenance and contents of any artefact."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from orthosis_cli.cli.options import DebugOpt, JsonOpt, cli_errors, emit_json


def main(
    file: Annotated[Path, typer.Argument(help="Any orthosis-cli artefact (HDF5 or YAML).")],
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Show what an artefact is, where it came from and what it holds."""
    with cli_errors(debug):
        from orthosis_cli.artefacts import describe

        d = describe(file)
        if json_:
            emit_json(d)
            return
        attrs = d["attributes"]
        typer.echo(f"{d['path']}  ({d['format']})")
        typer.echo(f"  {'kind:':<16} {attrs.get('kind', '(none: hand-written)')}")
        typer.echo(f"  {'schema_version:':<16} {attrs.get('schema_version', '-')}")
        prov = attrs.get("provenance", attrs)
        for key in ("created", "tool_version"):
            if key in prov:
                typer.echo(f"  {key + ':':<16} {prov[key]}")
        for rec in prov.get("inputs", []) or []:
            typer.echo(f"  {'input:':<16} {rec['path']}  sha256:{rec['sha256'][:16]}")
        extra = [
            k
            for k in attrs
            if k not in ("kind", "schema_version", "created", "tool_version", "inputs", "config", "provenance")
        ]
        for key in extra:
            typer.echo(f"  {key + ':':<16} {attrs[key]}")
        typer.echo("  contents:")
        contents = d["contents"]
        if isinstance(contents, dict):
            for name, meta in contents.items():
                shape = "x".join(str(s) for s in meta.get("shape", [])) if "shape" in meta else "group"
                typer.echo(f"    {name:<32} {shape} {meta.get('dtype', '')}")
        else:
            for name in contents:
                typer.echo(f"    {name}")
