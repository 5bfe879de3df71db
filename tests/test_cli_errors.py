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
