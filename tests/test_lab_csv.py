"""Lab data as labs have it: a column map, declared units, the delimiter detected, time on the right scale."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from orthosis_cli.cli.app import app
from orthosis_cli.errors import DataError
from orthosis_cli.identify import data as ds
from orthosis_cli.identify.lab_csv import CsvLayout, check_time_scale, read_csv

runner = CliRunner()
ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "datasets"
ANKLE = str(ROOT / "configs" / "paper" / "ankle.yaml")
SHANK_CFG = str(ROOT / "configs" / "identify" / "shank.yaml")
LAB = DATA / "shank_release_lab.csv"
LAB_COLUMNS = "trial=Trial,t=Time [ms],angle=Angle [deg],release_time=Release [ms]"
LAB_UNITS = "t=ms,release_time=ms,angle=deg"


def _shank(data: Path, out: Path, *extra: str) -> object:
    args = ["identify-shank", "--data", str(data), "--ankle", ANKLE, "--out", str(out), "--json", *extra]
    return runner.invoke(app, args)


def _params(res: object) -> dict[str, float]:
    assert res.exit_code == 0, res.output  # type: ignore[attr-defined]
    return json.loads(res.stdout)["params"]  # type: ignore[attr-defined]


def test_the_example_csv_is_the_shipped_dataset_as_a_lab_exports_it() -> None:
    lines = ["Trial;Time [ms];Angle [deg];Release [ms]"]
    with h5py.File(DATA / "shank_release.h5") as fh:
        for name in sorted(fh["trials"], key=lambda s: (len(s), s)):
            g = fh["trials"][name]
            rel = 1e3 * float(g.attrs["release_time_s"])
            for t, a in zip(g["t_s"][()], g["angle_rad"][()], strict=True):
                lines.append(f"{int(name) + 1};{1e3 * t:.1f};{np.degrees(a):.6f};{rel:.1f}".replace(".", ","))
    assert LAB.read_text(encoding="utf-8") == "\n".join(lines) + "\n"


def test_a_lab_csv_with_its_own_names_units_and_delimiter_gives_the_hdf5_estimates(tmp_path: Path) -> None:
    ref = _params(_shank(DATA / "shank_release.h5", tmp_path / "ref.h5", "-c", SHANK_CFG))
    lab = _params(_shank(LAB, tmp_path / "lab.h5", "-c", SHANK_CFG, "--columns", LAB_COLUMNS, "--units", LAB_UNITS))
    for name, value in ref.items():
        assert lab[name] == pytest.approx(value, rel=1e-5), name
    # the same mapping from a config's columns:/units: sections
    cfg = str(ROOT / "configs" / "identify" / "shank_lab_csv.yaml")
    assert _params(_shank(LAB, tmp_path / "cfg.h5", "-c", cfg)) == lab


def test_milliseconds_given_as_seconds_are_refused_with_a_hint(tmp_path: Path) -> None:
    res = _shank(LAB, tmp_path / "x.h5", "-c", SHANK_CFG, "--columns", LAB_COLUMNS, "--units", "angle=deg")
    assert res.exit_code == 7  # type: ignore[attr-defined]
    err = res.stderr.strip().splitlines()[-1]  # type: ignore[attr-defined]
    assert "trial 1 t_s samples at 0.5 Hz, far below any plausible rig rate" in err
    assert "(milliseconds given? declare them with --units t=ms" in err
    assert not (tmp_path / "x.h5").exists()


@pytest.mark.parametrize(
    ("t", "message"),
    [
        (np.arange(0, 7200, 0.04), "lasts 2 h, longer than any identification recording"),
        (np.arange(0, 1, 1e-6), "samples at 1e+06 Hz, far above any plausible rig rate"),
        (np.arange(0, 3000, 2.0), "samples at 0.5 Hz, far below"),
    ],
)
def test_time_on_an_implausible_scale_is_refused(t: np.ndarray, message: str) -> None:
    with pytest.raises(DataError, match=message.replace("+", r"\+").replace("(", r"\(")):
        check_time_scale("f.csv", "t_s", t)
    check_time_scale("f.csv", "t_s", np.arange(0, 120, 0.002))  # the rig's 500 Hz for 2 min passes


def test_a_semicolon_file_is_read_and_a_wrong_delimiter_is_named(tmp_path: Path) -> None:
    a = ds.read_ankle(DATA / "ankle_load.h5")
    src = tmp_path / "ankle.csv"
    src.write_text(
        "moment_nm;angle_rad\n"
        + "".join(f"{float(m)!r};{float(x)!r}\n" for m, x in zip(a.moment, a.angle, strict=True))
    )
    got = ds.read_ankle(src)
    np.testing.assert_array_equal(got.moment, a.moment)
    np.testing.assert_array_equal(got.angle, a.angle)
    with pytest.raises(DataError, match=r"found moment_nm;angle_rad \(read with delimiter ','\)"):
        read_csv(src, "ankle-load", CsvLayout(delimiter=","))


def test_declared_units_are_converted_to_si(tmp_path: Path) -> None:
    a = ds.read_ankle(DATA / "ankle_load.h5")
    src = tmp_path / "ankle.txt"
    rows = "".join(f"{float(1e3 * m)!r}\t{float(np.degrees(x))!r}\n" for m, x in zip(a.moment, a.angle, strict=True))
    src.write_text("Moment\tTheta\n" + rows)
    layout = CsvLayout().with_options("moment=Moment,angle=Theta", "moment=Nmm,angle=deg", None)
    got = ds.read_ankle(src, layout=layout)
    np.testing.assert_allclose(got.moment, a.moment, rtol=1e-12)
    np.testing.assert_allclose(got.angle, a.angle, rtol=1e-12)
    # and through the command, which fits the same foot
    out = tmp_path / "ankle.h5"
    res = runner.invoke(
        app,
        [
            "identify-ankle",
            "--data",
            str(src),
            "--columns",
            "moment=Moment,angle=Theta",
            "--units",
            "moment=Nmm,angle=deg",
            "--out",
            str(out),
            "--json",
        ],
    )
    ref = runner.invoke(
        app, ["identify-ankle", "--data", str(DATA / "ankle_load.h5"), "--out", str(tmp_path / "r.h5"), "--json"]
    )
    for name, value in _params(ref).items():
        assert _params(res)[name] == pytest.approx(value, rel=1e-6, abs=1e-9), name


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--columns", "time=Time"], "--columns time: unknown quantity (expected one of: t, angle"),
        (["--units", "t=min"], "--units t: expected one of s, ms for a time, got 'min'"),
        (["--units", "trial=s"], "--units trial: trial is a label and has no unit"),
        (["--columns", "moment=M"], "column map: moment is not read by shank-release"),
        (["--delimiter", "|"], "--delimiter '|': expected one of auto"),
        (["--set", "units.angle=grad"], "units.angle: expected one of rad, deg for a angle"),
        (["--set", "columns.tim=Time"], "--set columns.tim: unknown key"),
    ],
)
def test_a_bad_column_map_is_a_usage_error(tmp_path: Path, extra: list[str], message: str) -> None:
    res = _shank(LAB, tmp_path / "x.h5", *extra)
    assert res.exit_code == 2, res.output  # type: ignore[attr-defined]
    assert message in res.stderr  # type: ignore[attr-defined]


def test_csv_options_are_refused_for_an_hdf5_dataset(tmp_path: Path) -> None:
    res = _shank(DATA / "shank_release.h5", tmp_path / "x.h5", "--units", "t=ms")
    assert res.exit_code == 2
    assert "--units describe a CSV file; an HDF5 dataset is in SI units already" in res.stderr  # type: ignore[attr-defined]


def test_a_missing_column_line_cuts_a_header_that_is_really_a_whole_row(tmp_path: Path) -> None:
    # found by make fuzz: a header of 82 fields made a 468-character line
    src = tmp_path / "wide.csv"
    src.write_text("Trial;Time [ms];" + ";".join(f"col{i}" for i in range(80)) + "\n1;2\n")
    root = Path(__file__).resolve().parent.parent
    args = ["identify-shank", "--data", str(src), "--ankle", str(root / "configs" / "paper" / "ankle.yaml")]
    args += ["--config", str(root / "configs" / "identify" / "shank_lab_csv.yaml"), "--out", str(tmp_path / "s.h5")]
    res = CliRunner().invoke(app, args)
    line = res.stderr.strip()
    assert res.exit_code == 7 and "\n" not in line and len(line) - len(str(src)) < 300
    assert line.endswith("... (82 fields)") and "missing column 'Angle [deg]'" in line
