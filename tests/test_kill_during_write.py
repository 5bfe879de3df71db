"""SIGKILL at a random moment of every writer: the output path holds nothing or a whole artefact.

Each trial starts the command as a process, kills it (SIGKILL, no chance to clean up) after a random
delay, and checks the output: absent, or an HDF5 artefact with its kind that opens and reads whole.
Viability then resumes from its partial file when one is left.  ``make fuzz`` runs ``ORTHOSIS_FUZZ``
times as many trials.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest
from fuzz_support import FACTOR, PAPER, ROOT, tally, write_report

from orthosis_cli import artefacts
from orthosis_cli.errors import ArtefactError

IDENT = ROOT / "configs" / "identify"
DATA = ROOT / "datasets"
MODEL = str(PAPER / "model.yaml")
MBC = str(PAPER / "mbc.yaml")
TRIALS = 1 if FACTOR == 1 else 2 * FACTOR  # make test: one kill per writer (the ~60 s budget); make fuzz: more


#: the shards merge combines: a 41 x 41 map in chunks of 2 cells (about 4 s to merge, most of it writing)
SHARD_GRID = ["--set", "duration_s=0.05", "--set", "grid.knee_points=41", "--set", "grid.hip_points=41"]


def _writers(d: Path) -> dict[str, tuple[list[str], float]]:
    """Each writer's arguments (without --out) and how long to wait at most before the kill, s.

    ``d`` holds merge's two shards (:func:`shards`).
    """
    v = ["--set", "grid.knee_points=5", "--set", "grid.hip_points=9", "--set", "chunk_cells=3", "--workers", "1"]
    return {
        "simulate": (["simulate", "--model", MODEL, "--controller", MBC, "--config", str(PAPER / "simulate.yaml")], 4),
        "viability": (
            ["viability", "--model", MODEL, "--controller", MBC, "--config", str(PAPER / "viability.yaml"), *v],
            5,
        ),
        "robustness": (
            [
                "robustness",
                "--model",
                MODEL,
                "--controller",
                MBC,
                "--config",
                str(PAPER / "robustness.yaml"),
                "--set",
                "duration_s=1.0",
                "--workers",
                "1",
            ],
            5,
        ),
        "run-rig": (
            [
                "run-rig",
                "--model",
                MODEL,
                "--controller",
                MBC,
                "-e",
                "crouch-to-stand",
                "--truth",
                str(ROOT / "configs" / "rig" / "truth.yaml"),
                "--set",
                "trace=none",
            ],
            5,
        ),
        "synthesize": (
            [
                "synthesize",
                "--model",
                MODEL,
                "--type",
                "mbc",
                "--config",
                str(PAPER / "synthesize_mbc.yaml"),
                "--set",
                "starts=2",
                "--workers",
                "1",
            ],
            5,
        ),
        "identify-ankle": (
            ["identify-ankle", "--data", str(DATA / "ankle_load.h5"), "--config", str(IDENT / "ankle.yaml")],
            3,
        ),
        "identify-shank": (
            [
                "identify-shank",
                "--data",
                str(DATA / "shank_release.h5"),
                "--ankle",
                str(PAPER / "ankle.yaml"),
                "--config",
                str(IDENT / "shank.yaml"),
            ],
            3,
        ),
        "identify-thigh-torso": (
            [
                "identify-thigh-torso",
                "--data",
                str(DATA / "thigh_torso_excitation.h5"),
                "--config",
                str(IDENT / "thigh_torso.yaml"),
            ],
            4,
        ),
        "merge": (["merge", str(d / "v_1.h5"), str(d / "v_2.h5")], 4.5),
        "assemble": (
            [
                "assemble",
                "--shank",
                str(PAPER / "shank.yaml"),
                "--thigh-torso",
                str(PAPER / "thigh_torso.yaml"),
                "--ankle",
                str(PAPER / "ankle.yaml"),
                "--config",
                str(PAPER / "assemble.yaml"),
            ],
            3,
        ),
    }


def _whole_or_absent(out: Path) -> str | None:
    if not out.exists():
        return None
    try:
        state = artefacts.seal_state(out)
    except ArtefactError as exc:
        return f"{out}: {exc}"
    # every output is sealed once whole; a rig run's log, written in place, is open until its run ends
    if state != "sealed" and not (state == "open" and out.name.startswith("run-rig")):
        return f"{out} is {state}, not sealed"
    try:
        with h5py.File(out, "r") as fh:
            if "kind" not in fh.attrs:
                return f"{out} has no kind"
            fh.visititems(lambda name, obj: obj[()] if isinstance(obj, h5py.Dataset) else None)
            if "complete" in fh.attrs and not bool(fh.attrs["complete"]) and fh.attrs["kind"] != "orthosis/rig-run":
                return f"{out} is marked incomplete"
    except OSError as exc:
        return f"{out} is damaged: {exc}"
    return None


@pytest.fixture(scope="module", autouse=True)
def _report() -> object:
    yield None
    write_report()


@pytest.fixture(scope="module")
def shards(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with the two shards of one viability map, for merge."""
    d = tmp_path_factory.mktemp("shards")
    args = ["viability", "--model", MODEL, "--controller", MBC, *SHARD_GRID, "--set", "chunk_cells=2"]
    for k in (1, 2):
        cmd = [sys.executable, "-m", "orthosis_cli", *args, "--workers", "1", "--shard", f"{k}/2"]
        subprocess.run([*cmd, "--out", str(d / f"v_{k}.h5")], check=True, capture_output=True, timeout=300)
    return d


@pytest.mark.slow  # one trial of 2-5 s per writer under make test (about 35 s for the ten, with merge's shards)
@pytest.mark.parametrize("writer", list(_writers(Path())))
def test_a_sigkill_at_a_random_moment_leaves_nothing_or_a_whole_artefact(
    writer: str, tmp_path: Path, request: pytest.FixtureRequest
) -> None:
    inputs = request.getfixturevalue("shards") if writer == "merge" else tmp_path
    args, wait = _writers(inputs)[writer]
    rng = random.Random(f"{writer}-{os.environ.get('ORTHOSIS_FUZZ', '1')}-{time.time_ns() if FACTOR > 1 else 0}")
    for trial in range(TRIALS):
        out = tmp_path / f"{writer}_{trial}.h5"
        proc = subprocess.Popen(
            [sys.executable, "-m", "orthosis_cli", *args, "--out", str(out)],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        delay = rng.uniform(0.5, wait)
        try:
            proc.wait(timeout=delay)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGKILL)
            proc.wait()
        problem = _whole_or_absent(out)
        if problem is None and writer == "viability" and not out.exists():
            part = out.with_name(out.stem + ".partial.h5")
            if part.exists():
                res = subprocess.run(
                    [sys.executable, "-m", "orthosis_cli", *args, "--out", str(out), "--resume"],
                    capture_output=True,
                    text=True,
                    timeout=300,
                )
                if res.returncode == 3 and "damaged partial file" in res.stderr:
                    problem = None  # killed inside a write: refused cleanly, --overwrite restarts
                elif res.returncode != 0 or not out.exists():
                    problem = f"--resume after the kill: exit {res.returncode}: {res.stderr.strip()[-300:]}"
                else:
                    problem = _whole_or_absent(out)
        tally(f"kill {writer}", problem)
        assert problem is None, f"{writer}, trial {trial}, killed after {delay:.2f} s: {problem}"
        # the writers' temporary files may stay after a SIGKILL (no chance to clean up); never the output's name
        assert all(p.name.startswith(".") or p.suffix in (".h5", ".yaml", ".png", ".lock") for p in tmp_path.iterdir())
