"""Every model reader refuses a model that is no plant with one line and a documented exit code.

A fuzz corpus found a model whose link geometry overflowed the mass matrix and ended in an internal
error (exit 70, "Eigenvalues did not converge").  The parameters' physical ranges and the plant check
of :class:`~orthosis_cli.model.Model` are the one place that closes that class; these tests feed them
what a fuzzer makes (huge, tiny, zero, negative, NaN) for every key, through every command that loads a
model.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import pytest
import typer.main
from typer.testing import CliRunner

from orthosis_cli import config
from orthosis_cli.cli.app import app
from orthosis_cli.errors import ModelError
from orthosis_cli.model.io import read_model_params
from orthosis_cli.model.model import Model

runner = CliRunner()
ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"
MODEL = PAPER / "model.yaml"
FUZZ_VALUES = [1e308, 1e-300, 0.0, -1.0, math.nan]
#: the exit codes a bad model may end with (README, "Exit codes"): a config error or a model error
DOCUMENTED = {2, 5}

#: what each command that loads a model needs besides ``--model`` (the smallest valid rest)
COMMANDS: dict[str, list[str]] = {
    "analyze": ["--controller", str(PAPER / "mbc.yaml")],
    "noise-sweep": [],
    "plan": ["--config", str(PAPER / "plan.yaml"), "--knee-deg", "-20", "--hip-deg", "40", "--out", "{out}/plan.h5"],
    "recover-gains": [],
    "rig-serve": ["--experiment", "crouch-to-stand"],
    "robustness": ["--controller", str(PAPER / "lqr.yaml"), "--out", "{out}/rob.h5"],
    "run-rig": ["--controller", str(PAPER / "mbc.yaml"), "-e", "crouch-to-stand", "--out", "{out}/rig.h5"],
    "savable": ["--config", str(PAPER / "savable.yaml"), "--out", "{out}/sav.h5"],
    "simulate": ["--controller", str(PAPER / "mbc.yaml"), "--out", "{out}/sim.h5"],
    "synthesize": ["--type", "lqr", "--out", "{out}/lqr.h5"],
    "viability": ["--controller", str(PAPER / "mbc.yaml"), "--out", "{out}/via.h5"],
}


def _leaves(data: dict[str, Any], prefix: str = "") -> list[str]:
    keys = []
    for k, v in data.items():
        if isinstance(v, dict):
            keys += _leaves(v, f"{prefix}{k}.")
        elif isinstance(v, float | int) and not isinstance(v, bool):
            keys.append(prefix + k)
    return keys


MODEL_BODY = config.read_yaml(MODEL)
NUMERIC_KEYS = [k for k in _leaves(MODEL_BODY) if not k.startswith(("kind", "schema"))]


def _with(key: str, value: float, out: Path) -> Path:
    data = config.read_yaml(MODEL)
    node = data
    *path, last = key.split(".")
    for part in path:
        node = node[part]
    node[last] = value
    p = out / "model.yaml"
    p.write_text(config.dump_yaml(data))
    return p


def _one_line_refusal(res: Any, model: Path, key: str) -> None:
    assert res.exit_code in DOCUMENTED, (res.exit_code, res.output)
    assert "Traceback" not in res.output
    lines = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1, res.output
    assert str(model) in lines[0], lines[0]
    assert key.split(".")[-1] in lines[0] or "Phi" in lines[0], lines[0]


def test_the_commands_listed_here_are_every_command_that_loads_a_model() -> None:
    group = typer.main.get_command(app)
    loading = {name for name, cmd in group.commands.items() if any(p.name == "model" for p in cmd.params)}  # type: ignore[attr-defined]
    assert loading == set(COMMANDS)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_model_reader_refuses_an_overflowing_link_with_one_line(command: str, tmp_path: Path) -> None:
    model = _with("links.shank_length_m", 1e308, tmp_path)
    args = [a.replace("{out}", str(tmp_path)) for a in COMMANDS[command]]
    res = runner.invoke(app, [command, "--model", str(model), *args])
    _one_line_refusal(res, model, "shank_length_m")
    assert not [p for p in tmp_path.iterdir() if p.name != "model.yaml"], "nothing is written"


@pytest.mark.parametrize("value", FUZZ_VALUES, ids=["huge", "tiny", "zero", "negative", "nan"])
@pytest.mark.parametrize("key", NUMERIC_KEYS)
def test_a_fuzzed_model_key_is_refused_with_one_line_or_runs_never_an_internal_error(
    key: str, value: float, tmp_path: Path
) -> None:
    model = _with(key, value, tmp_path)
    try:
        Model(read_model_params(model)).check_plant()
    except (config.ConfigError, ModelError):
        refused = True
    else:
        refused = False
    res = runner.invoke(app, ["analyze", "--model", str(model), "--controller", str(PAPER / "mbc.yaml")])
    if refused:
        _one_line_refusal(res, model, key)
    else:  # a value inside the physical range (a bias of 0, a heel at -1 m) is a plant: it must run
        assert res.exit_code == 0, res.output


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("links.shank_length_m", 1e200),
        ("inertial.phi2_kg_m2", 1e-300),
        ("inertial.phi5_kg_m", -50.0),
        ("ankle_stiffness.k_p_nm_per_rad", 1e300),
        ("assumptions.gravity_m_per_s2", 1e300),
    ],
)
def test_a_model_that_no_device_has_is_refused_before_the_numerics(key: str, value: float, tmp_path: Path) -> None:
    model = _with(key, value, tmp_path)
    with pytest.raises((config.ConfigError, ModelError)):
        Model(read_model_params(model)).check_plant()


def test_a_mass_matrix_too_ill_conditioned_to_integrate_is_refused_with_its_condition_number() -> None:
    base = read_model_params(MODEL)
    Model(base).check_plant()
    # a trunk of 1e-9 kg m^2 about the hip: positive definite, but 1e8 times lighter than the shank
    thin = dataclasses.replace(base, inertial=dataclasses.replace(base.inertial, phi5_kg_m=1e-6, phi6_kg_m2=1e-9))
    with pytest.raises(ModelError, match=r"condition number [\d.e+]+ \(over 1e8\)"):
        Model(thin).check_plant()


PAPER = Path(__file__).resolve().parent.parent / "configs" / "paper"
RIG = PAPER.parent / "rig"


def _edited(src: Path, out: Path, edit: dict[str, Any]) -> Path:
    data = config.parse_yaml(src.read_text())
    for dotted, value in edit.items():
        node = data
        *path, last = dotted.split(".")
        for k in path:
            node = node.setdefault(k, {})
        node[last] = value
    import yaml

    out.write_text(yaml.safe_dump(data))
    return out


@pytest.mark.parametrize(
    ("name", "edit", "command"),
    [
        ("shank.yaml", {"inertia_kg_m2": 1e308}, "assemble"),
        ("thigh_torso.yaml", {"trunk_inertia_kg_m2": 329900.0}, "assemble"),
        ("viability.yaml", {"judging.zmp_supported_mass_kg": 1e308, "duration_s": 0.05}, "viability"),
        ("truth.yaml", {"legs.right_friction_scale": 1000.0}, "run-rig"),
    ],
)
def test_a_parameter_out_of_range_that_only_combined_files_make_names_the_file_that_gave_it(
    name: str, edit: dict[str, Any], command: str, tmp_path: Path
) -> None:
    """What make fuzz found: these were refused as a "built-in default", naming no file."""
    src = (RIG if name == "truth.yaml" else PAPER) / name
    f = _edited(src, tmp_path / name, edit)
    out = tmp_path / "out.h5"
    if command == "assemble":
        parts = {"shank.yaml": "--shank", "thigh_torso.yaml": "--thigh-torso"}
        others = {"--shank": PAPER / "shank.yaml", "--thigh-torso": PAPER / "thigh_torso.yaml"}
        others[parts[name]] = f
        args = ["assemble", "--config", str(PAPER / "assemble.yaml"), "--ankle", str(PAPER / "ankle.yaml")]
        args += [a for k, v in others.items() for a in (k, str(v))]
    elif command == "viability":
        args = ["viability", "--model", str(PAPER / "model.yaml"), "--controller", str(PAPER / "mbc.yaml")]
        args += ["--config", str(f), "--set", "grid.knee_points=2", "--set", "grid.hip_points=2"]
    else:
        args = ["run-rig", "--model", str(PAPER / "model.yaml"), "--controller", str(PAPER / "mbc.yaml")]
        args += ["-e", "crouch-to-stand", "--truth", str(f), "--set", "trace=none"]
    res = runner.invoke(app, [*args, "--out", str(out)])
    lines = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert res.exit_code == 2 and len(lines) == 1, res.output
    assert str(f) in lines[0] and "built-in default" not in lines[0], lines[0]
    assert not out.exists()


def test_what_make_fuzz_found_at_factor_20_ends_in_one_short_line(tmp_path: Path) -> None:
    """Three examples of a make fuzz run: two were internal errors (exit 70), one a 467-character line."""
    ident = PAPER.parent / "identify"
    data = PAPER.parent.parent / "datasets"
    tt = tmp_path / "thigh_torso.yaml"
    tt.write_text("thigh_length_m: 1.0e+308\n")  # overflowed the regressor: SVD did not converge
    csv = tmp_path / "lab.csv"
    rows = (data / "shank_release_lab.csv").read_text().splitlines()
    rows[120] = "1e308;" + rows[120].split(";", 1)[1]  # a trial label of 309 digits
    csv.write_text("\n".join(rows) + "\n")
    cases = [
        (["identify-thigh-torso", "--data", str(data / "thigh_torso_excitation.h5"), "--config", str(tt)], 2),
        (
            [
                *["identify-shank", "--data", str(csv), "--ankle", str(PAPER / "ankle.yaml")],
                *["--config", str(ident / "shank_lab_csv.yaml")],
            ],
            7,
        ),
        (
            [
                *["run-rig", "--model", str(PAPER / "model.yaml"), "--controller", str(PAPER / "mbc.yaml")],
                *["-e", "crouch-to-stand", "--set", "safety.torque_limit_nm=1e308"],
            ],
            2,
        ),
    ]
    for args, code in cases:
        res = runner.invoke(app, [*args, "--out", str(tmp_path / "out.h5")])
        lines = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
        assert res.exit_code == code and len(lines) == 1 and len(lines[0]) < 200, res.output


def test_what_the_third_make_fuzz_run_found_ends_in_one_short_line_naming_the_key(tmp_path: Path) -> None:
    """A count past int64 (exit 70 writing HDF5), gravity 1e308 (a 424-character line), a gain limit 1e308
    (exit 70 from infs in the design's bounds): each is now refused with the key, exit 2, nothing written."""
    tt = tmp_path / "thigh_torso.yaml"
    tt.write_text("gravity_m_per_s2: 1.0e+308\n")
    vi = tmp_path / "viability.yaml"
    vi.write_text("chunk_cells: 1000000000000000000000000000000\n")
    de = tmp_path / "design.yaml"
    text = (PAPER / "design_lqr.yaml").read_text()
    de.write_text(text.replace("linear_p_limit_nm_per_rad: 100.0", "linear_p_limit_nm_per_rad: 1.0e+308"))
    data = ROOT / "datasets" / "thigh_torso_excitation.h5"
    cases = [
        (["identify-thigh-torso", "--data", str(data), "--config", str(tt)], "gravity_m_per_s2"),
        (
            ["viability", "--model", str(MODEL), "--controller", str(PAPER / "mbc.yaml"), "--config", str(vi)],
            "chunk_cells",
        ),
        (
            [
                *[
                    "synthesize",
                    "--model",
                    str(MODEL),
                    "--type",
                    "linear",
                    "--objective",
                    "viability",
                    "--config",
                    str(de),
                ]
            ],
            "linear_p_limit_nm_per_rad",
        ),
    ]
    for args, key in cases:
        out = tmp_path / "out.h5"
        res = runner.invoke(app, [*args, "--out", str(out)])
        lines = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
        assert res.exit_code == 2 and len(lines) == 1 and len(lines[0]) < 200, res.output
        assert key in lines[0] and not out.exists()


def test_a_regressor_with_every_column_zero_names_four_of_them_and_counts_the_rest() -> None:
    import numpy as np

    from orthosis_cli.identify.regression import _weak_terms_hint

    names = [f"term_{i}" for i in range(10)]
    hint = _weak_terms_hint(np.zeros((50, 10)), names, 1e4)
    assert hint == " (column(s) term_0, term_1, term_2, term_3 and 6 more are zero)"
