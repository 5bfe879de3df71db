"""``orthosis info``: kind, schema version, provenance and contents of any artefact."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from orthosis_cli.artefacts import describe
from orthosis_cli.jobs import JobResult

#: an attribute longer than this is shortened in the plain-text listing (``--json`` has it all)
_WIDTH = 120


def show(value: Any) -> str:
    """One attribute as a person reads it: numbers to 4 significant figures, no ``None`` or ``nan``.

    A JSON text is shown as its keys (or its items, when short), since the whole of it is in ``--json``.

    Parameters
    ----------
    value : Any
        An attribute's value, as :func:`orthosis_cli.artefacts.describe` gives it.
    """
    if value is None:
        return "-"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.4g}"
    if isinstance(value, list):
        text = ", ".join(show(v) for v in value)
        return f"[{text}]" if len(text) <= _WIDTH else f"[{len(value)} values]"
    if isinstance(value, str) and value[:1] in "{[":
        try:
            parsed = json.loads(value)
        except ValueError:
            parsed = None
        if isinstance(parsed, list) and all(isinstance(v, (str, int, float)) for v in parsed):
            return show(parsed)
        if isinstance(parsed, dict):
            scalars = all(not isinstance(v, (dict, list)) for v in parsed.values())
            text = ", ".join(f"{k}: {show(v)}" for k, v in parsed.items()) if scalars else ", ".join(parsed)
            return "{" + text + "}" if len(text) <= _WIDTH else f"{{{len(parsed)} keys}}"
    text = str(value).replace("\n", " ")
    return text if len(text) <= _WIDTH else text[: _WIDTH - 3] + "..."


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
    if "seal" in d:
        lines.append(f"  {'seal:':<16} {d['seal']}")
    prov = attrs.get("provenance", attrs)
    for key in ("created", "tool_version"):
        if key in prov:
            lines.append(f"  {key + ':':<16} {prov[key]}")
    inputs = prov.get("inputs", []) or []
    records = isinstance(inputs, list) and all(
        isinstance(r, dict) and isinstance(r.get("path"), str) and isinstance(r.get("sha256"), str) for r in inputs
    )
    if records:
        for rec in inputs:
            lines.append(f"  {'input:':<16} {rec['path']}  sha256:{rec['sha256'][:16]}")
    else:  # a header edited by hand: shown as it is, not as input records
        lines.append(f"  {'inputs:':<16} {show(inputs)}")
    skip = ("kind", "schema_version", "created", "tool_version", "inputs", "config", "provenance")
    lines += [f"  {key + ':':<16} {show(attrs[key])}" for key in attrs if key not in skip]
    lines.append("  contents:")
    contents = d["contents"]
    if isinstance(contents, dict):
        for name, meta in contents.items():
            shape = "x".join(str(s) for s in meta.get("shape", [])) if "shape" in meta else "group"
            lines.append(f"    {name:<32} {shape} {meta.get('dtype', '')}".rstrip())
            for key, value in meta.get("attributes", {}).items():
                lines.append(f"      {key + ':':<20} {show(value)}")
    else:
        lines += [f"    {name}" for name in contents]
    return JobResult(summary=d, lines=lines)
