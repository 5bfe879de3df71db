"""Shipped configs and datasets by name (``paper:mbc``), and ``orthosis examples``."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

import orthosis_cli
from orthosis_cli.cli.app import app
from orthosis_cli.errors import ConfigError, OutputExistsError
from orthosis_cli.resources import copy_examples, is_name, names, resolve

ROOT = Path(__file__).resolve().parent.parent
runner = CliRunner()


def test_a_name_stands_for_the_shipped_file_and_anything_else_is_a_path(tmp_path: Path) -> None:
    assert resolve("paper:mbc").read_bytes() == (ROOT / "configs/paper/mbc.yaml").read_bytes()
    assert resolve("rig:truth").samefile(ROOT / "configs/rig/truth.yaml")
    assert resolve("datasets:ankle_load").samefile(ROOT / "datasets/ankle_load.h5")
    assert resolve("paper:mbc.yaml") == resolve("paper:mbc")
    for path in ("./paper:mbc", "configs/paper/mbc.yaml", "paper:", "other:mbc", "paper:a/b"):
        assert not is_name(path) and resolve(path) == Path(path)
    assert "mbc_integral" in names("paper") and "thigh_torso_excitation" in names("datasets")


def test_an_unknown_name_is_refused_with_the_names_that_exist() -> None:
    with pytest.raises(ConfigError, match=r"paper:nope: no shipped paper file 'nope' \(expected one of: .*mbc"):
        resolve("paper:nope")
    res = runner.invoke(app, ["simulate", "--model", "paper:nope", "--controller", "paper:mbc", "--out", "x.h5"])
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert res.exit_code == 2 and len(lines) == 1 and lines[0].startswith("error: paper:nope:")


def test_the_api_and_the_commands_read_the_names() -> None:
    assert type(orthosis_cli.load("paper:model")).__name__ == "Model"
    assert type(orthosis_cli.load("datasets:ankle_load")).__name__ == "AnkleData"
    res = runner.invoke(app, ["analyze", "--model", "paper:model", "--controller", "paper:lqr", "--json"])
    assert res.exit_code == 0 and '"stable": true' in res.output


def test_examples_copies_the_shipped_files_and_refuses_to_overwrite(tmp_path: Path) -> None:
    files = copy_examples(tmp_path / "mine")
    assert (tmp_path / "mine/configs/paper/model.yaml").read_bytes() == (ROOT / "configs/paper/model.yaml").read_bytes()
    assert (tmp_path / "mine/datasets/shank_release.h5").exists() and len(files) >= 25
    with pytest.raises(OutputExistsError):
        copy_examples(tmp_path / "mine")
    res = runner.invoke(app, ["examples", str(tmp_path / "mine")])
    assert res.exit_code == 4 and "use --overwrite" in res.output
    assert runner.invoke(app, ["examples", str(tmp_path / "mine"), "--overwrite"]).exit_code == 0
