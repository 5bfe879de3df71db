from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from orthosis_cli import __version__
from orthosis_cli.cli.app import app

runner = CliRunner()


def test_version_flag_prints_tool_version() -> None:
    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0
    assert __version__ in res.stdout


def test_analyze_json_has_the_documented_keys(paper_dir: Path) -> None:
    res = runner.invoke(
        app,
        ["analyze", "--model", str(paper_dir / "model.yaml"), "--controller", str(paper_dir / "mbc.yaml"), "--json"],
    )
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert {"A", "eigenvalues", "P", "D", "J", "stable", "nullspace_ratios"} <= set(d)
    assert len(d["A"]) == 6 and len(d["eigenvalues"]) == 6
    assert d["stable"] is True
