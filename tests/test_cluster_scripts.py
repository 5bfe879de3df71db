"""The SLURM scripts of docs/slurm run as a job array would run them, with the shards as plain processes."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
SLURM = ROOT / "docs" / "slurm"
PAPER = ROOT / "configs" / "paper"
SMALL = "grid: {knee_deg: [-30.0, 0.0], hip_deg: [-20.0, 60.0], knee_points: 5, hip_points: 6}\nchunk_cells: 4\n"


def _env(**extra: str) -> dict[str, str]:
    # sbatch runs the script with the user's environment: here, the orthosis of this checkout on PATH
    return {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}", **extra}


def _maps(path: Path) -> dict[str, np.ndarray]:
    with h5py.File(path, "r") as fh:
        return {k: fh[k][()] for k in fh if isinstance(fh[k], h5py.Dataset) and k != "chunk_done"}


@pytest.mark.slow
def test_the_job_array_script_run_as_three_shard_processes_and_merged_equals_one_unsharded_map(tmp_path: Path) -> None:
    cfg = tmp_path / "small.yaml"
    cfg.write_text(SMALL)
    shards = tmp_path / "shards"
    shards.mkdir()
    args = ["bash", str(SLURM / "viability_array.sbatch"), str(PAPER / "model.yaml"), str(PAPER / "mbc.yaml")]
    # the array's tasks run side by side, as on the cluster
    procs = [
        subprocess.Popen(
            [*args, str(cfg), str(shards)],
            env=_env(SLURM_ARRAY_TASK_ID=str(k), SLURM_ARRAY_TASK_COUNT="3", SLURM_CPUS_PER_TASK="1"),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for k in (1, 2, 3)
    ]
    for p in procs:
        _, err = p.communicate()
        assert p.returncode == 0, err
    merge = subprocess.run(
        ["bash", str(SLURM / "merge_shards.sbatch"), str(shards)], env=_env(), capture_output=True, text=True
    )
    assert merge.returncode == 0, merge.stderr
    whole = tmp_path / "whole.h5"
    one = subprocess.run(
        [
            *[sys.executable, "-m", "orthosis_cli", "viability", "--model", str(PAPER / "model.yaml")],
            *["--controller", str(PAPER / "mbc.yaml"), "--config", str(cfg), "--workers", "1", "--out", str(whole)],
        ],
        capture_output=True,
        text=True,
    )
    assert one.returncode == 0, one.stderr
    a, b = _maps(shards / "map.h5"), _maps(whole)
    assert sorted(a) == sorted(b) and "outcome" in a
    for k in a:
        assert a[k].tobytes() == b[k].tobytes(), k


def test_the_job_array_script_outside_an_array_says_what_it_needs(tmp_path: Path) -> None:
    env = {k: v for k, v in _env().items() if not k.startswith("SLURM_")}
    res = subprocess.run(
        ["bash", str(SLURM / "viability_array.sbatch"), "m.h5", "c.yaml", "v.yaml", str(tmp_path)],
        env=env,
        capture_output=True,
        text=True,
    )
    assert res.returncode != 0 and "run under sbatch --array" in res.stderr


def test_the_dask_jobqueue_example_is_valid_python() -> None:
    path = SLURM / "dask_cluster.py"  # it needs a SLURM cluster to run: here only that it parses
    compile(path.read_text(), str(path), "exec")
