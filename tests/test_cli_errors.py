"""Bad input: one line naming the file and the field, a non-zero exit, and no output file."""

from __future__ import annotations

import shutil
from pathlib import Path

import h5py
import pytest
from typer.testing import CliRunner

from orthosis_cli.cli.app import app

runner = CliRunner()


def _edit(src: Path, dst: Path, old: str, new: str) -> Path:
    text = src.read_text()
    assert old in text
    dst.write_text(text.replace(old, new))
    return dst


def _assemble(paper: Path, out: Path, *extra: str, shank: Path | None = None) -> object:
    return runner.invoke(
        app,
        [
            "assemble",
            "--shank",
            str(shank or paper / "shank.yaml"),
            "--thigh-torso",
            str(paper / "thigh_torso.yaml"),
            "--ankle",
            str(paper / "ankle.yaml"),
            "--out",
            str(out),
            *extra,
        ],
    )


def _analyze(model: Path, controller: Path, *extra: str) -> object:
    return runner.invoke(app, ["analyze", "--model", str(model), "--controller", str(controller), *extra])


def _one_error_line(res: object) -> str:
    err = res.stderr.strip().splitlines()  # type: ignore[attr-defined]
    assert len(err) == 1, res.stderr  # type: ignore[attr-defined]
    assert err[0].startswith("error: ")
    assert "Traceback" not in res.output  # type: ignore[attr-defined]
    return err[0]


@pytest.mark.parametrize(
    "old,new,field,expect",
    [
        (
            "  shank_length_m: 0.300\n",
            "  shank_length_m: 0.300\n  shank_lenght_m: 0.3\n",
            "links.shank_lenght_m",
            "unknown key",
        ),
        ("phi2_kg_m2: 0.8568", "phi2_kg_m2: heavy", "inertial.phi2_kg_m2", "expected a number"),
        ("  phi4_kg_m2: 0.7428\n", "", "inertial.phi4_kg_m2", "missing required key"),
        ("phi6_kg_m2: 0.3299", "phi6_kg_m2: -0.3299", "inertial.phi6_kg_m2", "positive"),
        ("shank_mass_kg: 1.0", "shank_mass_kg: -1.0", "assumptions.shank_mass_kg", "positive"),
        ("k_d_nm_per_rad: 109.0", "k_d_nm_per_rad: 0", "ankle_stiffness.k_d_nm_per_rad", "positive"),
        ("theta_0_rad: -0.0665", "theta_0_rad: -3.81", "ankle_stiffness.theta_0_rad", "radians"),
    ],
)
def test_bad_model_field_is_named_with_its_file(
    tmp_path: Path, paper_dir: Path, old: str, new: str, field: str, expect: str
) -> None:
    bad = _edit(paper_dir / "model.yaml", tmp_path / "bad.yaml", old, new)
    res = _analyze(bad, paper_dir / "mbc.yaml")
    assert res.exit_code == 2  # type: ignore[attr-defined]
    line = _one_error_line(res)
    assert str(bad) in line and field in line and expect in line


def test_gains_file_passed_as_a_model_is_refused(paper_dir: Path) -> None:
    res = _analyze(paper_dir / "mbc.yaml", paper_dir / "mbc.yaml")
    assert res.exit_code == 3  # type: ignore[attr-defined]
    line = _one_error_line(res)
    assert "mbc.yaml" in line and "orthosis/controller" in line and "expected orthosis/model" in line


def test_wrong_parameter_set_passed_to_assemble_leaves_no_output(tmp_path: Path, paper_dir: Path) -> None:
    out = tmp_path / "model.h5"
    res = _assemble(paper_dir, out, shank=paper_dir / "thigh_torso.yaml")
    assert res.exit_code == 3  # type: ignore[attr-defined]
    assert "expected orthosis/shank-params" in _one_error_line(res)
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_truncated_hdf5_model_gives_a_clear_error(tmp_path: Path, paper_dir: Path) -> None:
    good = tmp_path / "model.h5"
    assert _assemble(paper_dir, good).exit_code == 0  # type: ignore[attr-defined]
    truncated = tmp_path / "truncated.h5"
    truncated.write_bytes(good.read_bytes()[:1000])
    res = _analyze(truncated, paper_dir / "mbc.yaml")
    assert res.exit_code == 3  # type: ignore[attr-defined]
    assert "truncated.h5" in _one_error_line(res)


def test_bad_shank_parameters_in_assemble_leave_no_output(tmp_path: Path, paper_dir: Path) -> None:
    bad = _edit(paper_dir / "shank.yaml", tmp_path / "shank.yaml", "inertia_kg_m2: 0.00452", "inertia_kg_m2: -1")
    out = tmp_path / "model.h5"
    res = _assemble(paper_dir, out, shank=bad)
    assert res.exit_code == 2  # type: ignore[attr-defined]
    line = _one_error_line(res)
    assert "shank.yaml" in line and "inertia_kg_m2" in line
    assert not out.exists()


def test_existing_output_is_refused_without_overwrite(tmp_path: Path, paper_dir: Path) -> None:
    out = tmp_path / "model.yaml"
    assert _assemble(paper_dir, out).exit_code == 0  # type: ignore[attr-defined]
    before = out.read_bytes()
    res = _assemble(paper_dir, out)
    assert res.exit_code == 4  # type: ignore[attr-defined]
    assert "--overwrite" in _one_error_line(res)
    assert out.read_bytes() == before
    assert _assemble(paper_dir, out, "--overwrite").exit_code == 0  # type: ignore[attr-defined]


def test_set_override_is_type_checked_like_the_file(paper_dir: Path) -> None:
    res = _analyze(paper_dir / "model.yaml", paper_dir / "mbc.yaml", "--set", "objective.w_real=abc")
    assert res.exit_code == 2  # type: ignore[attr-defined]
    assert "objective.w_real: expected a number" in _one_error_line(res)
    res = _analyze(paper_dir / "model.yaml", paper_dir / "mbc.yaml", "--set", "friction_mode=sticky")
    assert res.exit_code == 2  # type: ignore[attr-defined]
    assert "friction_mode" in _one_error_line(res)


def test_debug_shows_the_traceback(paper_dir: Path) -> None:
    res = runner.invoke(
        app, ["analyze", "--model", str(paper_dir / "mbc.yaml"), "--controller", str(paper_dir / "mbc.yaml"), "--debug"]
    )
    assert res.exit_code == 3
    assert "Traceback" in res.stderr


def test_assembled_hdf5_carries_provenance(tmp_path: Path, paper_dir: Path) -> None:
    out = tmp_path / "model.h5"
    cfg = tmp_path / "assemble.yaml"
    shutil.copy(paper_dir / "assemble.yaml", cfg)
    assert _assemble(paper_dir, out, "--config", str(cfg)).exit_code == 0  # type: ignore[attr-defined]
    with h5py.File(out) as fh:
        assert fh.attrs["kind"] == "orthosis/model"
        assert fh.attrs["schema_version"] == 1
        assert "thigh_torso_mass_kg: 9.47" in fh.attrs["config"]
        assert fh.attrs["tool_version"]
        inputs = fh.attrs["inputs"]
        for name in ("shank.yaml", "thigh_torso.yaml", "ankle.yaml", "assemble.yaml"):
            assert name in inputs
    res = runner.invoke(app, ["info", str(out)])
    assert res.exit_code == 0
    assert "orthosis/model" in res.stdout and "sha256" in res.stdout


# -- outputs checked before any work; inputs recognised by content --------------------------------


def _sim(paper: Path, out: Path, *extra: str) -> object:
    model, ctrl = str(paper / "model.yaml"), str(paper / "mbc.yaml")
    return runner.invoke(app, ["simulate", "--model", model, "--controller", ctrl, "--out", str(out), *extra])


@pytest.mark.parametrize("name", ["traj.yaml", "traj.txt"])
def test_an_out_suffix_the_command_does_not_write_is_refused(tmp_path: Path, paper_dir: Path, name: str) -> None:
    res = _sim(paper_dir, tmp_path / name)
    assert res.exit_code == 2
    assert f"{name}: --out must be an HDF5 file (.h5, .hdf5)" in res.output
    assert not (tmp_path / name).exists()


def test_identify_refuses_a_yaml_out_it_would_fill_with_hdf5(tmp_path: Path) -> None:
    data = Path(__file__).resolve().parent.parent / "datasets" / "ankle_load.h5"
    res = runner.invoke(app, ["identify-ankle", "--data", str(data), "--out", str(tmp_path / "ankle.yaml")])
    assert res.exit_code == 2 and "--out must be an HDF5 file" in res.output
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("plot", "message"),
    [("nodir/f.png", "output folder"), ("f.xyz", "--plot must be a figure (.png, .pdf")],
)
def test_a_bad_plot_path_is_refused_before_the_output_is_written(
    tmp_path: Path, paper_dir: Path, plot: str, message: str
) -> None:
    res = _sim(paper_dir, tmp_path / "x.h5", "--plot", str(tmp_path / plot))
    assert res.exit_code == 2 and message in res.output
    assert not (tmp_path / "x.h5").exists()


def test_compare_without_plot_is_refused(tmp_path: Path, paper_dir: Path) -> None:
    res = _sim(paper_dir, tmp_path / "x.h5", "--compare")
    assert res.exit_code == 2 and "--compare" in res.output and "needs --plot" in res.output


def test_a_binary_file_given_where_yaml_is_read_is_one_clear_line(tmp_path: Path, paper_dir: Path) -> None:
    png = tmp_path / "fig.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)))
    res = runner.invoke(app, ["analyze", "--model", str(png), "--controller", str(paper_dir / "mbc.yaml")])
    assert res.exit_code == 2
    assert "fig.png: not a text file; expected YAML (or an HDF5 artefact)" in res.output
    assert "internal error" not in res.output


def test_an_hdf5_artefact_is_read_as_hdf5_whatever_its_name(tmp_path: Path, paper_dir: Path) -> None:
    h5 = tmp_path / "model.h5"
    assert _assemble(paper_dir, h5).exit_code == 0  # type: ignore[attr-defined]
    renamed = tmp_path / "model_without_suffix"
    h5.rename(renamed)
    res = runner.invoke(app, ["analyze", "--model", str(renamed), "--controller", str(paper_dir / "mbc.yaml")])
    assert res.exit_code == 0, res.output


@pytest.mark.parametrize("name", ["missing.yaml", "missing.h5", "missing.csv"])
def test_a_missing_input_exits_2_whatever_its_type(tmp_path: Path, paper_dir: Path, name: str) -> None:
    gone = str(tmp_path / name)
    if name.endswith(".csv"):
        args = ["identify-ankle", "--data", gone, "--out", str(tmp_path / "a.h5")]
    else:
        args = ["analyze", "--model", gone, "--controller", str(paper_dir / "mbc.yaml")]
    res = runner.invoke(app, args)
    assert res.exit_code == 2 and f"{gone}: file not found" in res.output


def test_merge_of_a_missing_shard_names_it(tmp_path: Path) -> None:
    res = runner.invoke(app, ["merge", str(tmp_path / "s1.h5"), "--out", str(tmp_path / "m.h5")])
    assert res.exit_code == 2 and "s1.h5: file not found" in res.output


def test_a_malformed_dask_address_is_a_usage_error(tmp_path: Path, paper_dir: Path) -> None:
    pytest.importorskip("distributed", reason="dask.distributed is in the [cluster] extra")
    res = runner.invoke(
        app,
        ["synthesize", "--model", str(paper_dir / "model.yaml"), "--type", "mbc", "--out", str(tmp_path / "g.h5"),
         "--dask", "notanaddress"],
    )  # fmt: skip
    assert res.exit_code == 2 and "--dask notanaddress: expected a scheduler address" in res.output


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ["-c", "simulate.yaml", "--set", "initial.knee_dg=1"],
            "--set initial.knee_dg: unknown key (did you mean 'knee_deg'? expected one of",
        ),
        (["--model-set", "assumptions.supported_mas_kg=3"], "--model-set assumptions.supported_mas_kg: unknown key"),
        (["--set", "duration_s.x=3"], "--set duration_s.x: 'duration_s' is not a section"),
        (["-c", "simulate.yaml", "--set", "initial.velocities_deg_s=1"], "expected a list of numbers, got 1"),
    ],
)
def test_a_bad_override_is_reported_against_the_option_that_gave_it(
    tmp_path: Path, paper_dir: Path, extra: list[str], message: str
) -> None:
    extra = [str(paper_dir / e) if e.endswith(".yaml") else e for e in extra]
    res = _sim(paper_dir, tmp_path / "x.h5", *extra)
    assert res.exit_code == 2 and message in res.output, res.output
    if "unknown key" in message:
        assert "simulate.yaml" not in res.output and "model.yaml" not in res.output


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("assumptions.supported_mass_kg=abc", "--model-set assumptions.supported_mass_kg=abc: expected a number"),
        ("assumptions.supported_mass_kg=-3", "--model-set assumptions.supported_mass_kg=-3: must be a positive"),
        ("assumptions={supported_mass_kg: x}", "assumptions={supported_mass_kg: x}: assumptions.supported_mass_kg:"),
    ],
)
def test_a_bad_model_set_value_is_blamed_on_the_option_not_the_model_file(
    tmp_path: Path, paper_dir: Path, value: str, message: str
) -> None:
    # user trial (issue 27): the line named model.yaml, which holds another value there
    res = _sim(paper_dir, tmp_path / "x.h5", "--model-set", value)
    line = _one_error_line(res)
    assert res.exit_code == 2 and line.startswith("error: --model-set ") and message in line, line
    assert "model.yaml" not in line and not (tmp_path / "x.h5").exists()


def test_a_model_set_that_makes_the_model_invalid_names_the_option_with_the_file(
    tmp_path: Path, paper_dir: Path
) -> None:
    res = _sim(paper_dir, tmp_path / "x.h5", "--model-set", "inertial.phi2_kg_m2=1e-9")
    line = _one_error_line(res)
    assert res.exit_code == 5
    assert line.startswith(f"error: {paper_dir / 'model.yaml'} with --model-set inertial.phi2_kg_m2=1e-9: inertial: ")


def test_a_truth_override_typo_keeps_its_truth_prefix(tmp_path: Path, paper_dir: Path) -> None:
    args = ["run-rig", "--model", str(paper_dir / "model.yaml"), "--controller", str(paper_dir / "mbc.yaml")]
    res = runner.invoke(
        app, [*args, "-e", "crouch-to-stand", "--set", "truth.feat=free", "--out", str(tmp_path / "r.h5")]
    )
    assert res.exit_code == 2 and "--set truth.feat: unknown key" in res.output


def test_workers_and_dask_together_are_refused(tmp_path: Path, paper_dir: Path) -> None:
    res = runner.invoke(
        app,
        ["synthesize", "--model", str(paper_dir / "model.yaml"), "--type", "mbc", "--out", str(tmp_path / "g.h5"),
         "--workers", "2", "--dask", "tcp://127.0.0.1:8786"],
    )  # fmt: skip
    assert res.exit_code == 2 and "--workers and --dask: give one" in res.output


def test_an_empty_h5_is_a_damaged_artefact_not_an_empty_yaml(tmp_path: Path, paper_dir: Path) -> None:
    empty = tmp_path / "empty.h5"
    empty.write_bytes(b"")
    res = runner.invoke(app, ["analyze", "--model", str(empty), "--controller", str(paper_dir / "mbc.yaml")])
    assert res.exit_code == 3 and "empty.h5: not a readable HDF5 file" in res.output


def test_a_link_length_that_overflows_eq11_is_a_config_error_not_an_internal_one(tmp_path: Path) -> None:
    # found by make fuzz: 1e308 m squared raised OverflowError (exit 70); the link's physical range
    # now refuses it in the config, before Eq. 11 is computed
    paper = Path(__file__).resolve().parent.parent / "configs" / "paper"
    args = ["assemble", "--shank", str(paper / "shank.yaml"), "--thigh-torso", str(paper / "thigh_torso.yaml")]
    args += ["--ankle", str(paper / "ankle.yaml"), "--config", str(paper / "assemble.yaml")]
    res = CliRunner().invoke(app, [*args, "--set", "links.shank_length_m=1e308", "--out", str(tmp_path / "m.yaml")])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "links.shank_length_m" in lines[0]
    assert lines[0].startswith("error: --set links.shank_length_m=1e308: ")  # the override's value, not the file's
    assert "a physical device's range" in lines[0]
    assert not (tmp_path / "m.yaml").exists()


def test_an_unknown_key_names_its_closest_match_and_cuts_a_long_list_of_allowed_keys(
    tmp_path: Path, paper_dir: Path
) -> None:
    # the design config has 26 top-level keys: the line stays short and still points at the right one
    args = ["synthesize", "--model", str(paper_dir / "model.yaml"), "--type", "mbc", "--objective", "viability"]
    res = runner.invoke(
        app,
        [
            *args,
            "--config",
            str(paper_dir / "design_mbc.yaml"),
            "--set",
            "duraton_s=1",
            "--out",
            str(tmp_path / "d.h5"),
        ],
    )
    line = res.stderr.strip()
    assert res.exit_code == 2 and "\n" not in line
    assert line.startswith("error: --set duraton_s: unknown key (did you mean 'duration_s'? expected one of: cma, ")
    assert line.endswith(" more)") and len(line) < 300


def test_a_criterion_2_spread_with_no_physical_draws_names_the_config_and_key(tmp_path: Path, paper_dir: Path) -> None:
    # found by make fuzz: the line named the spread but not the file it came from
    args = ["robustness", "--model", str(paper_dir / "model.yaml"), "--controller", str(paper_dir / "mbc.yaml")]
    cfg = paper_dir / "robustness.yaml"
    res = runner.invoke(
        app,
        [
            *args,
            "--config",
            str(cfg),
            "--set",
            "criteria.identified.relative_std=50000",
            "--out",
            str(tmp_path / "r.h5"),
        ],
    )
    assert res.exit_code == 2, res.output
    # since the sweep of make fuzz, a spread above 100% is refused as the override, before any draw
    assert res.stderr.strip() == (
        "error: --set criteria.identified.relative_std=50000: must be within [0, 1] (a physical device's range), "
        "got 50000.0"
    )


def test_a_start_with_no_balanced_ankle_names_the_model_and_the_config(tmp_path: Path, paper_dir: Path) -> None:
    # found by make fuzz: the model's balanced_ankle_range_deg [-30, 0] leaves the crouch no ankle; exit 5 named no file
    args = ["simulate", "--model", str(paper_dir / "model.yaml"), "--controller", str(paper_dir / "mbc.yaml")]
    cfg = paper_dir / "simulate.yaml"
    res = runner.invoke(
        app,
        [*args, "--config", str(cfg), "--model-set", "assumptions.balanced_ankle_range_deg=[-30.0,0.0]",
         "--out", str(tmp_path / "s.h5")],
    )  # fmt: skip
    assert res.exit_code == 5, res.output
    line = res.stderr.strip()
    assert line.startswith(f"error: {paper_dir / 'model.yaml'} with {cfg}: no balanced ankle angle within [-30, 0] deg")


def test_a_bad_value_given_by_set_names_the_override_not_the_config_file_that_holds_another(
    tmp_path: Path, paper_dir: Path
) -> None:
    # the line named simulate.yaml, whose duration_s is 5.0: a user would look for the error in the wrong place
    args = ["simulate", "--model", str(paper_dir / "model.yaml"), "--controller", str(paper_dir / "mbc.yaml")]
    args += ["--config", str(paper_dir / "simulate.yaml"), "--set", "duration_s=-1", "--out", str(tmp_path / "s.h5")]
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    assert res.stderr.strip() == "error: --set duration_s=-1: must be a positive number, got -1.0"
    # a bad value in the file itself still names the file
    cfg = tmp_path / "simulate.yaml"
    cfg.write_text((paper_dir / "simulate.yaml").read_text().replace("duration_s: 5.0", "duration_s: -1"))
    res = runner.invoke(app, [*args[:5], "--config", str(cfg), "--out", str(tmp_path / "s.h5")])
    assert (
        res.exit_code == 2 and res.stderr.strip() == f"error: {cfg}: duration_s: must be a positive number, got -1.0"
    ), res.output
