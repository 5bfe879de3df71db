"""``orthosis info``: kind, schema version, provenance and contents of any artefact."""

from __future__ import annotations

from pathlib import Path

from orthosis_cli.artefacts import describe
from orthosis_cli.jobs import JobResult


def run(file: Path) -> JobResult:
    """What an artefact is, where it came from and what it holds.

    Parameters
    ----------
    file : Path
        Any orthosis-cli artefact (HDF5 or YAML).
    """
    d = describe(file)
    attrs = d["attributes"]
    lines = [f"{d['path']}  ({d['format']})"]
    lines.append(f"  {'kind:':<16} {attrs.get('kind', '(none: hand-written)')}")
    lines.append(f"  {'schema_version:':<16} {attrs.get('schema_version', '-')}")
    prov = attrs.get("provenance", attrs)
    for key in ("created", "tool_version"):
        if key in prov:
            lines.append(f"  {key + ':':<16} {prov[key]}")
    for rec in prov.get("inputs", []) or []:
        lines.append(f"  {'input:':<16} {rec['path']}  sha256:{rec['sha256'][:16]}")
    skip = ("kind", "schema_version", "created", "tool_version", "inputs", "config", "provenance")
    lines += [f"  {key + ':':<16} {attrs[key]}" for key in attrs if key not in skip]
    lines.append("  contents:")
    contents = d["contents"]
    if isinstance(contents, dict):
        for name, meta in contents.items():
            shape = "x".join(str(s) for s in meta.get("shape", [])) if "shape" in meta else "group"
            lines.append(f"    {name:<32} {shape} {meta.get('dtype', '')}")
    else:
        lines += [f"    {name}" for name in contents]
    return JobResult(summary=d, lines=lines)
