"""An output that cannot be written is refused at once: one line, exit 2, before any work."""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from typer.testing import CliRunner

from orthosis_cli import artefacts
from orthosis_cli.cli.app import app
from orthosis_cli.errors import OutputNotWritableError

runner = CliRunner()
ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"
MODEL, MBC = str(PAPER / "model.yaml"), str(PAPER / "mbc.yaml")


def _lock(path: Path, on: bool) -> None:
    # root ignores permission bits, so there the folder is made immutable instead (as in the report)
    if os.geteuid() == 0:
        subprocess.run(["chattr", "+i" if on else "-i", str(path)], check=True, capture_output=True)
    else:
        path.chmod(0o555 if on else 0o755)


@pytest.fixture
def locked(tmp_path: Path) -> Iterator[Path]:
    """A folder nothing can be written in (read-only for a user, immutable for root)."""
    if os.geteuid() == 0 and shutil.which("chattr") is None:
        pytest.skip("running as root without chattr: no way to make a folder unwritable")
    folder = tmp_path / "locked"
    folder.mkdir()
    (folder / "old.h5").write_bytes(b"")
    try:
        _lock(folder, True)
    except subprocess.CalledProcessError:
        pytest.skip("this file system does not support the immutable flag")
    try:
        yield folder
    finally:
        _lock(folder, False)


def _commands(out: Path) -> dict[str, list[str]]:
    o = str(out)
    return {
        "simulate": ["simulate", "--model", MODEL, "--controller", MBC, "--out", o],
        "viability": ["viability", "--model", MODEL, "--controller", MBC, "--out", o],
        # the full default multistart takes a minute: refused in well under that
        "synthesize": ["synthesize", "--model", MODEL, "--type", "mbc", "--out", o],
        "robustness": ["robustness", "--model", MODEL, "--controller", MBC, "--out", o],
        "identify-ankle": ["identify-ankle", "--data", str(ROOT / "datasets/ankle_load.h5"), "--out", o],
        "run-rig": ["run-rig", "--model", MODEL, "--controller", MBC, "-e", "crouch-to-stand", "--out", o],
        "assemble": [
            "assemble", "--shank", str(PAPER / "shank.yaml"), "--thigh-torso", str(PAPER / "thigh_torso.yaml"),
            "--ankle", str(PAPER / "ankle.yaml"), "--out", o,
        ],
    }  # fmt: skip


@pytest.mark.parametrize("command", list(_commands(Path("x.h5"))))
def test_an_unwritable_output_folder_is_refused_before_any_work(locked: Path, command: str) -> None:
    out = locked / "out.h5"
    t0 = time.perf_counter()
    res = runner.invoke(app, _commands(out)[command])
    elapsed = time.perf_counter() - t0
    assert res.exit_code == 2, res.output
    err = res.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {out}: cannot write in the folder {locked}"), res.stderr
    assert "internal error" not in res.output
    assert elapsed < 10, f"{command} took {elapsed:.1f} s before refusing"  # a guard, not a benchmark


def test_an_unwritable_plot_is_refused_with_its_option(locked: Path, tmp_path: Path) -> None:
    res = runner.invoke(
        app,
        [
            "simulate",
            "--model",
            MODEL,
            "--controller",
            MBC,
            "--out",
            str(tmp_path / "s.h5"),
            "--plot",
            str(locked / "f.png"),
        ],
    )
    assert res.exit_code == 2, res.output
    assert "cannot write in the folder" in res.stderr
    assert not (tmp_path / "s.h5").exists()


def test_an_immutable_or_read_only_existing_output_is_not_replaced(tmp_path: Path) -> None:
    out = tmp_path / "old.h5"
    out.write_bytes(b"")
    if os.geteuid() == 0:
        if shutil.which("chattr") is None:
            pytest.skip("running as root without chattr")
        subprocess.run(["chattr", "+i", str(out)], check=True)
    else:
        out.chmod(0o444)
    try:
        with pytest.raises(OutputNotWritableError, match="read-only or immutable"):
            artefacts.check_output(out, overwrite=True)
    finally:
        if os.geteuid() == 0:
            subprocess.run(["chattr", "-i", str(out)], check=True)


def test_a_permission_error_during_the_work_is_one_line_and_not_an_internal_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from orthosis_cli.jobs import simulate

    def denied(*args: object, **kwargs: object) -> None:
        raise PermissionError(13, "Permission denied", str(tmp_path / "late.h5"))

    monkeypatch.setattr(simulate, "run", denied)
    res = runner.invoke(app, ["simulate", "--model", MODEL, "--controller", MBC, "--out", str(tmp_path / "late.h5")])
    assert res.exit_code == 2
    assert res.stderr.strip() == f"error: {tmp_path / 'late.h5'}: permission denied (Permission denied)"


def _fsize_limited(limit_bytes: int) -> None:
    import resource
    import signal

    # a write past RLIMIT_FSIZE fails with EFBIG (as a full disk fails with ENOSPC) instead of killing the process
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))


def test_a_merge_whose_output_write_fails_blames_the_output_not_the_shards(tmp_path: Path) -> None:
    import sys

    small = ["--set", "duration_s=0.05", "--set", "grid.knee_points=3", "--set", "grid.hip_points=4"]
    args = ["viability", "--model", MODEL, "--controller", MBC, *small, "--set", "chunk_cells=2", "--workers", "1"]
    shards = [tmp_path / f"v_{k}.h5" for k in (1, 2)]
    for k, sp in enumerate(shards, start=1):
        ok = runner.invoke(app, [*args, "--shard", f"{k}/2", "--out", str(sp)])
        assert ok.exit_code == 0, ok.output
    out = tmp_path / "merged.h5"
    limit = min(sp.stat().st_size for sp in shards) // 2  # the shards read whole; the merged file cannot be written
    res = subprocess.run(
        [sys.executable, "-m", "orthosis_cli", "merge", *map(str, shards), "--out", str(out)],
        capture_output=True,
        text=True,
        preexec_fn=lambda: _fsize_limited(limit),
        timeout=120,
    )
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2, res.stderr
    assert len(lines) == 1 and lines[0].startswith(f"error: {out}: writing failed"), res.stderr
    assert "damaged" not in res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v_1.h5", "v_2.h5"]  # no output, no temporary file
