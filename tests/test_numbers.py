"""Numbers as researchers write them: YAML 1.2's floats in config files, artefacts and --set."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import pytest

from orthosis_cli.config import apply_overrides, from_mapping, load, parse_override, parse_yaml
from orthosis_cli.errors import ConfigError
from orthosis_cli.sim.simulate import SimulateConfig

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize(
    "text,value",
    [
        ("1e-3", 1e-3),
        ("1E-3", 1e-3),
        (".5", 0.5),
        ("-.5", -0.5),
        ("+.5e-2", 0.005),
        ("-2e+1", -20.0),
        ("5.", 5.0),
        ("1.0e-3", 1e-3),
        ("1_000.5", 1000.5),
        ("inf", math.inf),
        ("-inf", -math.inf),
        (".inf", math.inf),
        ("-.Inf", -math.inf),
    ],
)
def test_every_common_spelling_of_a_float_is_a_number(text: str, value: float) -> None:
    assert parse_yaml(text) == value
    assert parse_yaml(f"dt_s: {text}") == {"dt_s": value}
    assert parse_override(f"integrator.dt_s={text}") == ("integrator.dt_s", value)


@pytest.mark.parametrize("text", ["1e-3abc", "e5", ".", "1e", "abc", "0.1.2"])
def test_words_that_only_look_numeric_stay_strings(text: str) -> None:
    assert parse_yaml(text) == text


def test_integers_and_booleans_keep_their_types() -> None:
    assert parse_yaml("[3, -4, 0x1f, true]") == [3, -4, 31, True]


def test_a_set_override_in_scientific_notation_is_accepted() -> None:
    cfg = load(SimulateConfig, None, ["integrator.dt_s=1e-3", "integrator.rtol=1E-6", "duration_s=.5"])
    assert cfg.integrator.dt_s == 1e-3
    assert cfg.integrator.rtol == 1e-6
    assert cfg.duration_s == 0.5


def test_a_config_file_in_scientific_notation_is_accepted(tmp_path: Path) -> None:
    path = tmp_path / "simulate.yaml"
    path.write_text("duration_s: 2e0\nintegrator:\n  dt_s: 1e-3\n  atol: 1E-9\n  sample_rate_hz: 1e+3\n")
    cfg = load(SimulateConfig, path)
    assert (cfg.duration_s, cfg.integrator.dt_s, cfg.integrator.atol) == (2.0, 1e-3, 1e-9)
    assert cfg.integrator.sample_rate_hz == 1000.0


def test_an_integral_float_is_accepted_for_an_integer_field() -> None:
    from orthosis_cli.sim.viability import ViabilityConfig

    cfg = from_mapping(ViabilityConfig, apply_overrides({}, ["grid.knee_points=1.3e1"], "--set"), "--set")
    assert cfg.grid.knee_points == 13
    with pytest.raises(ConfigError, match=r"expected an integer, got 13\.5"):
        from_mapping(ViabilityConfig, apply_overrides({}, ["grid.knee_points=13.5"], "--set"), "--set")
    # past 2**53 a float is no exact integer: 1e308 is refused as it reads, not turned into 309 digits
    with pytest.raises(ConfigError, match=r"grid.knee_points: expected an integer, got 1e\+308$"):
        from_mapping(ViabilityConfig, apply_overrides({}, ["grid.knee_points=1e308"], "--set"), "--set")


@pytest.mark.parametrize("text", ["nan", ".nan", "NaN", "inf", "-inf"])
def test_nan_and_inf_are_refused_where_a_finite_number_is_meant(text: str) -> None:
    with pytest.raises(ConfigError, match=r"integrator\.dt_s: expected a finite number"):
        load(SimulateConfig, None, [f"integrator.dt_s={text}"])


def test_a_config_value_in_scientific_notation_runs_through_the_cli(tmp_path: Path, paper_dir: Path) -> None:
    from typer.testing import CliRunner

    from orthosis_cli.cli.app import app

    res = CliRunner().invoke(
        app,
        [
            "simulate",
            "--model",
            str(paper_dir / "model.yaml"),
            "--controller",
            str(paper_dir / "mbc.yaml"),
            "--out",
            str(tmp_path / "sim.h5"),
            "--set",
            "integrator.dt_s=1e-3",
            "--set",
            "duration_s=5e-1",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output


def test_every_yaml_reader_of_the_package_goes_through_the_one_loader() -> None:
    # PyYAML's own loaders read 1e-3 as a string; only config.parse_yaml has the YAML 1.2 float rule
    offenders = []
    for path in sorted((ROOT / "orthosis_cli").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (
                isinstance(node, ast.Attribute)
                and node.attr in ("safe_load", "load", "full_load", "unsafe_load")
                and isinstance(node.value, ast.Name)
                and node.value.id == "yaml"
            ):
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert [o.split(":")[0] for o in offenders] == ["orthosis_cli/config.py"], offenders


def test_inf_is_no_limit_where_a_null_limit_means_none() -> None:
    cfg = load(SimulateConfig, None, ["plant.torque_limit_nm=inf"])
    assert cfg.plant.torque_limit_nm is None
    assert load(SimulateConfig, None, ["plant.torque_limit_nm=17.2"]).plant.torque_limit_nm == 17.2
    for text in ("-inf", "nan"):
        with pytest.raises(ConfigError, match=r"plant\.torque_limit_nm: expected a finite number"):
            load(SimulateConfig, None, [f"plant.torque_limit_nm={text}"])
