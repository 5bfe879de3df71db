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


def test_cli_start_up_imports_no_numerical_libraries() -> None:
    """Heavy imports live inside command bodies, so `orthosis --help` starts fast."""
    import subprocess
    import sys

    code = (
        "import sys, orthosis_cli.cli.app\n"
        "print(','.join(m for m in ('numpy', 'scipy', 'h5py', 'matplotlib', 'can') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == ""


def test_python_dash_m_runs_the_same_app() -> None:
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "orthosis_cli", "--version"], capture_output=True, text=True)
    assert res.returncode == 0
    assert __version__ in res.stdout
