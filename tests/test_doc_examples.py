"""The README's shell examples and docs/identification.md's CSV example run as they are written.

The commands are taken from the documents themselves, so an example that stops working (an option
renamed, a default changed) fails here.  The README's placeholders (``model.h5``, ``mbc.yaml``,
``fine.yaml``) are made in the working folder first: the model assembled from Tables 3-5, the
paper's MBC, and a small viability grid.  The Dask example runs against a local cluster in place of
``tcp://10.0.0.5:8786``, and the SLURM array once per task id.  About 30 s in all.
"""

from __future__ import annotations

import glob
import json
import os
import re
import shlex
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest
from typer.testing import CliRunner

from orthosis_cli.cli.app import app

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"
runner = CliRunner()


def blocks(path: Path, lang: str) -> list[str]:
    """The fenced code blocks of ``path`` whose language is ``lang`` ("" for none)."""
    return [body for tag, body in re.findall(r"^```(\w*)\n(.*?)^```", path.read_text(), re.S | re.M) if tag == lang]


def commands(block: str) -> list[str]:
    """The ``orthosis`` command lines of a block, continuation lines joined and comments dropped."""
    joined = re.sub(r"\\\n\s*", " ", block)
    out = []
    for line in joined.splitlines():
        line = line.split(" # ")[0].strip()
        if line.startswith("$ "):
            line = line[2:]
        if line.startswith("orthosis "):
            out.append(line)
    return out


def run(line: str, env: dict[str, str] | None = None) -> object:
    """One command line, in-process, with its variables and globs expanded as a shell would."""
    if env:
        for k, v in env.items():
            line = line.replace(f"${{{k}}}", v).replace(f"${k}", v)
    args: list[str] = []
    for word in shlex.split(line)[1:]:
        args += sorted(glob.glob(word)) if "*" in word else [word]
    return runner.invoke(app, args)


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    monkeypatch.chdir(tmp_path)
    yield tmp_path


@pytest.mark.slow
def test_readme_shell_examples_run(workdir: Path) -> None:
    readme = ROOT / "README.md"
    sh = [b for b in blocks(readme, "sh") if commands(b)]
    assert len(sh) >= 3
    # the placeholders the examples name
    res = run(
        f"orthosis assemble --shank {PAPER / 'shank.yaml'} --thigh-torso {PAPER / 'thigh_torso.yaml'} "
        f"--ankle {PAPER / 'ankle.yaml'} --out model.h5"
    )
    assert res.exit_code == 0, res.output  # type: ignore[attr-defined]
    shutil.copy(PAPER / "mbc.yaml", workdir / "mbc.yaml")
    # 16 cells in 16 chunks, so that each of the 16 array tasks has one
    (workdir / "fine.yaml").write_text(
        "grid: {knee_points: 4, hip_points: 4}\nduration_s: 0.2\nchunk_cells: 1\n", encoding="utf-8"
    )
    cluster = None
    ran = 0
    try:
        for i, block in enumerate(sh):
            # each block in a folder of its own (two write map.h5), with the placeholders
            here = workdir / f"block{i}"
            here.mkdir()
            for name in ("model.h5", "mbc.yaml", "fine.yaml"):
                shutil.copy(workdir / name, here / name)
            os.chdir(here)
            array = re.search(r"#SBATCH --array=1-(\d+)", block)
            for line in commands(block):
                if "--dask" in line:
                    distributed = pytest.importorskip("distributed", reason="the Dask example needs the cluster extra")
                    if cluster is None:
                        cluster = distributed.LocalCluster(
                            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
                        )
                    line = re.sub(r"--dask \S+", f"--dask {cluster.scheduler_address}", line)
                if array and "SLURM_ARRAY_TASK_ID" in line:
                    for task in range(1, int(array.group(1)) + 1):
                        env = {"SLURM_ARRAY_TASK_ID": str(task), "SLURM_CPUS_PER_TASK": "1"}
                        res = run(line, env)
                        assert res.exit_code == 0, f"{line} (task {task})\n{res.output}"  # type: ignore[attr-defined]
                else:
                    res = run(line)
                    assert res.exit_code == 0, f"{line}\n{res.output}"  # type: ignore[attr-defined]
                ran += 1
    finally:
        if cluster is not None:
            cluster.close()
    assert ran >= 7
    maps = sorted(p.parent.name for p in workdir.glob("block*/map.h5"))
    assert len(maps) == 3  # the packaged names, Dask, and the merged SLURM shards
    assert (workdir / "block0" / "mine" / "configs").is_dir()


def test_readme_python_api_example_runs(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(ROOT)  # its paths are relative to the checkout
    # the other python block starts a SLURM cluster (dask-jobqueue), which a test cannot
    (code,) = [b for b in blocks(ROOT / "README.md", "python") if "orthosis_cli.load" in b]
    exec(compile(code, "README.md", "exec"), {})  # the README's own example, as a reader would paste it
    printed = capsys.readouterr().out  # the eigenvalues as [real, imag] pairs, Sect. 4.1's -29.47 first
    assert printed.startswith("[[-29.47")


def _docs_workdir(workdir: Path) -> None:
    for d in ("datasets", "configs"):
        os.symlink(ROOT / d, workdir / d)


@pytest.mark.slow
def test_identification_csv_example_runs_as_documented(workdir: Path) -> None:
    _docs_workdir(workdir)
    doc = ROOT / "docs" / "identification.md"
    csv_lines = [line for b in blocks(doc, "sh") for line in commands(b) if ".csv" in line]
    assert len(csv_lines) == 2
    params = []
    for line in csv_lines:
        res = run(line + " --json")
        assert res.exit_code == 0, f"{line}\n{res.output}"  # type: ignore[attr-defined]
        params.append(json.loads(res.stdout)["params"])  # type: ignore[attr-defined]
    assert params[0] == params[1]  # the options and the config's sections read the file alike
    assert (workdir / "shank_lab.h5").exists() and (workdir / "shank_lab_config.h5").exists()
    # the CSV's header as the document shows it
    shown = next(b for b in blocks(doc, "") if b.startswith("Trial;")).splitlines()
    assert (ROOT / "datasets" / "shank_release_lab.csv").read_text().splitlines()[: len(shown)] == shown


def test_identification_error_example_prints_what_the_document_shows(workdir: Path) -> None:
    _docs_workdir(workdir)
    doc = ROOT / "docs" / "identification.md"
    (block,) = [b for b in blocks(doc, "") if b.startswith("$ orthosis identify-shank")]
    line, *expected = block.strip().splitlines()
    res = run(line[2:])
    assert res.exit_code == 7
    assert res.stderr.strip().splitlines()[-len(expected) :] == expected  # type: ignore[attr-defined]


def test_the_rig_code_map_names_modules_that_exist() -> None:
    # user trial (issue 27): it named rig/serve.py and rig/plot.py, which are jobs/serve.py and plots/rig.py
    doc = (ROOT / "docs" / "rig.md").read_text()
    table = doc.split("## Code map (`orthosis_cli/rig/`)", 1)[1].split("\n## ", 1)[0]
    named = [m for row in re.findall(r"^\| (.*?) \|", table, re.M) for m in re.findall(r"`([\w/.]+\.(?:py|dbc))`", row)]
    assert len(named) >= 15
    missing = [n for n in named if not ((ROOT / n) if "/" in n else (ROOT / "orthosis_cli" / "rig" / n)).is_file()]
    assert missing == []


def test_the_quick_start_is_two_make_targets_that_create_the_venv_themselves() -> None:
    # user trial (issue 27): the quick start should not need `make venv`; it says why, and the Makefile agrees
    readme = (ROOT / "README.md").read_text()
    quick = readme.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"^```sh\n(.*?)^```", quick, re.S | re.M)
    assert [line.split("#")[0].strip() for line in block.strip().splitlines()] == ["make reproduce", "make test"]
    assert "`make venv` does only that step" in " ".join(quick.split())
    makefile = (ROOT / "Makefile").read_text()
    for target in ("test", "venv"):
        assert re.search(rf"^{target}: \$\(STAMP\)", makefile, re.M), target
    # make reproduce's results depend on the code stamp, which is made after the venv (and its manifest.mk on it)
    assert re.search(r"^\$\(D\): \$\(CODE\) \| \$\(STAMP\)$", makefile, re.M)
    assert re.search(r"^\$\(OUT\)/manifest\.mk: configs/paper/reproduce\.yaml \$\(D\)$", makefile, re.M)
    assert re.search(r"^\$\(STAMP\):.*\n\t\$\(PYTHON\) -m venv \$\(VENV\)", makefile, re.M)
