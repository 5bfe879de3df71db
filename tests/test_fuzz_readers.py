"""Every config and artefact reader, fuzzed through the command that reads it (hypothesis).

Each example mutates a shipped file (keys dropped or duplicated, types swapped, NaN, inf, huge, tiny,
negative and empty values; HDF5 files truncated, bytes flipped, datasets and attributes edited) and
runs the command in-process with minimal work (tiny grids, 0.05 s horizons).  It must end in exit 0
with a readable output, or in a documented exit code with one short line naming the file: never exit
70, a traceback or a hang.  ``make fuzz`` runs ``ORTHOSIS_FUZZ`` times as many examples.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

import h5py
import pytest
from fuzz_support import (
    FACTOR,
    PAPER,
    ROOT,
    apply_h5_edits,
    byte_damage,
    damage,
    describe,
    examples,
    h5_edit,
    load_base,
    mutated_yaml,
    small_limits,
    tally,
    time_limit,
    verdict,
)
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from orthosis_cli import config
from orthosis_cli.cli.app import app
from orthosis_cli.errors import ConfigError
from orthosis_cli.savable.config import SavableConfig

runner = CliRunner()
RIG = ROOT / "configs" / "rig"
IDENT = ROOT / "configs" / "identify"
DATA = ROOT / "datasets"
SHORT = "experiments.crouch_to_stand.duration_s=0.05"


def fuzz(n: int) -> settings:
    """Hypothesis settings for ``n`` examples (times ``ORTHOSIS_FUZZ``), no deadline, no example database."""
    return settings(
        max_examples=examples(n),
        deadline=None,
        suppress_health_check=list(HealthCheck),
        database=None,
        derandomize=FACTOR == 1,  # make test: the same examples every run; make fuzz: new ones
        phases=[Phase.explicit, Phase.generate],  # no shrinking: a failing example is shown as found
    )


@pytest.fixture(scope="module", autouse=True)
def _small_limits() -> Iterator[None]:
    with small_limits():
        yield


def _run(reader: str, args: list[str], files: list[Path], out: Path | None) -> None:
    with time_limit(example=describe(args, files[0])):
        res = runner.invoke(app, args)
    problem = verdict(res, files, out)
    tally(reader, problem)
    assert problem is None, f"{reader}: {problem}"


def _simulate(model: Path, controller: Path, cfg: Path, out: Path) -> list[str]:
    return ["simulate", "--model", str(model), "--controller", str(controller), "--config", str(cfg), "--out", str(out)]


def _short_sim(d: Path) -> Path:
    p = d / "simulate_short.yaml"
    if not p.exists():
        import yaml

        p.write_text(yaml.safe_dump(load_base(PAPER / "simulate.yaml", duration_s=0.05)))
    return p


# -- YAML configs and hand-editable artefacts ------------------------------------------------------

Build = Callable[[Path, Path, Path], list[str]]  # (mutated file, scratch folder, out) -> argv


def _model_cmd(f: Path, d: Path, out: Path) -> list[str]:
    return _simulate(f, PAPER / "mbc.yaml", _short_sim(d), out)


def _controller_cmd(f: Path, d: Path, out: Path) -> list[str]:
    return _simulate(PAPER / "model.yaml", f, _short_sim(d), out)


def _simulate_cmd(f: Path, d: Path, out: Path) -> list[str]:
    return _simulate(PAPER / "model.yaml", PAPER / "mbc.yaml", f, out)


def _viability_cmd(f: Path, d: Path, out: Path) -> list[str]:
    return [
        "viability",
        "--model",
        str(PAPER / "model.yaml"),
        "--controller",
        str(PAPER / "mbc.yaml"),
        "--config",
        str(f),
        "--workers",
        "1",
        "--out",
        str(out),
    ]


def _robustness_cmd(f: Path, d: Path, out: Path) -> list[str]:
    return [
        "robustness",
        "--model",
        str(PAPER / "model.yaml"),
        "--controller",
        str(PAPER / "mbc.yaml"),
        "--config",
        str(f),
        "--workers",
        "1",
        "--out",
        str(out),
    ]


def _rig_cmd(rig: Path | None, truth: Path, out: Path) -> list[str]:
    args = ["run-rig", "--model", str(PAPER / "model.yaml"), "--controller", str(PAPER / "mbc.yaml")]
    args += ["-e", "crouch-to-stand", "--truth", str(truth), "--out", str(out)]
    if rig is not None:
        return [*args, "--config", str(rig)]
    return [*args, "--set", SHORT, "--set", "trace=none"]


def _assemble_cmd(part: str) -> Build:
    def build(f: Path, d: Path, out: Path) -> list[str]:
        parts = {
            "shank": PAPER / "shank.yaml",
            "thigh-torso": PAPER / "thigh_torso.yaml",
            "ankle": PAPER / "ankle.yaml",
        }
        cfg = PAPER / "assemble.yaml"
        if part == "config":
            cfg = f
        else:
            parts[part] = f
        args = ["assemble"] + [a for k, v in parts.items() for a in (f"--{k}", str(v))]
        return [*args, "--config", str(cfg), "--out", str(out)]

    return build


def _identify_cmd(command: str, data: Path, extra: list[str]) -> Build:
    def build(f: Path, d: Path, out: Path) -> list[str]:
        return [command, "--data", str(data), *extra, "--config", str(f), "--out", str(out)]

    return build


YAML_READERS: dict[str, tuple[Path, dict[str, object], Build, int]] = {
    "model.yaml (simulate)": (PAPER / "model.yaml", {}, _model_cmd, 25),
    "controller mbc.yaml (simulate)": (PAPER / "mbc.yaml", {}, _controller_cmd, 15),
    "controller lqr.yaml (simulate)": (PAPER / "lqr.yaml", {}, _controller_cmd, 10),
    "controller mbc_integral.yaml (simulate)": (PAPER / "mbc_integral.yaml", {}, _controller_cmd, 5),
    "simulate.yaml (simulate)": (PAPER / "simulate.yaml", {"duration_s": 0.05}, _simulate_cmd, 20),
    "viability.yaml (viability)": (
        PAPER / "viability.yaml",
        {"duration_s": 0.05, "grid__knee_points": 2, "grid__hip_points": 2},
        _viability_cmd,
        20,
    ),
    "robustness.yaml (robustness)": (PAPER / "robustness.yaml", {"duration_s": 0.05}, _robustness_cmd, 10),
    "rig.yaml (run-rig)": (
        RIG / "rig.yaml",
        {"experiments__crouch_to_stand__duration_s": 0.05, "trace": "none"},
        lambda f, d, out: _rig_cmd(f, RIG / "truth.yaml", out),
        15,
    ),
    "truth.yaml (run-rig)": (RIG / "truth.yaml", {}, lambda f, d, out: _rig_cmd(None, f, out), 15),
    "assemble.yaml (assemble)": (PAPER / "assemble.yaml", {}, _assemble_cmd("config"), 10),
    "shank.yaml (assemble)": (PAPER / "shank.yaml", {}, _assemble_cmd("shank"), 10),
    "thigh_torso.yaml (assemble)": (PAPER / "thigh_torso.yaml", {}, _assemble_cmd("thigh-torso"), 10),
    "ankle.yaml (assemble)": (PAPER / "ankle.yaml", {}, _assemble_cmd("ankle"), 10),
    "identify ankle.yaml (identify-ankle)": (
        IDENT / "ankle.yaml",
        {},
        _identify_cmd("identify-ankle", DATA / "ankle_load.h5", []),
        10,
    ),
    "identify shank.yaml (identify-shank)": (
        IDENT / "shank.yaml",
        {},
        _identify_cmd("identify-shank", DATA / "shank_release.h5", ["--ankle", str(PAPER / "ankle.yaml")]),
        8,
    ),
    "identify shank_lab_csv.yaml (identify-shank)": (
        IDENT / "shank_lab_csv.yaml",
        {},
        _identify_cmd("identify-shank", DATA / "shank_release_lab.csv", ["--ankle", str(PAPER / "ankle.yaml")]),
        5,
    ),
    "controller mbc_third.yaml (simulate)": (PAPER / "mbc_third.yaml", {}, _controller_cmd, 5),
    "controller lqr_integral.yaml (simulate)": (PAPER / "lqr_integral.yaml", {}, _controller_cmd, 5),
    "controller mbc_linearized.yaml (simulate)": (PAPER / "mbc_linearized.yaml", {}, _controller_cmd, 5),
    "controller passive.yaml (simulate)": (PAPER / "passive.yaml", {}, _controller_cmd, 5),
    "controller mbc_appendix2.yaml (simulate)": (PAPER / "mbc_appendix2.yaml", {}, _controller_cmd, 5),
    "analyze.yaml (analyze)": (
        PAPER / "analyze.yaml",
        {},
        lambda f, d, out: [
            "analyze",
            "--model",
            str(PAPER / "model.yaml"),
            "--controller",
            str(PAPER / "mbc.yaml"),
            "--config",
            str(f),
        ],
        10,
    ),
    "recover_mbc.yaml (recover-gains)": (
        PAPER / "recover_mbc.yaml",
        {},
        lambda f, d, out: [
            "recover-gains",
            "--model",
            str(PAPER / "model.yaml"),
            "--config",
            str(f),
            "--out",
            str(out),
        ],
        10,
    ),
    "soak.yaml (run-rig)": (
        RIG / "soak.yaml",
        {"experiments__crouch_to_stand__duration_s": 0.05, "trace": "none"},
        lambda f, d, out: _rig_cmd(f, RIG / "truth.yaml", out),
        5,
    ),
}

#: readers whose command writes no output file (analyze prints), or a YAML one
NO_OUTPUT = {"analyze.yaml (analyze)"}
YAML_OUTPUT = {"recover_mbc.yaml (recover-gains)"}


#: further inputs an error may rightly name (an identification's data, when the fit it allows is unphysical)
INPUTS = {
    "identify ankle.yaml (identify-ankle)": [DATA / "ankle_load.h5"],
    "identify shank.yaml (identify-shank)": [DATA / "shank_release.h5"],
    "identify shank_lab_csv.yaml (identify-shank)": [DATA / "shank_release_lab.csv"],
}


@pytest.mark.slow
@pytest.mark.parametrize("reader", list(YAML_READERS))
def test_a_mutated_yaml_file_ends_in_a_clean_exit(reader: str, tmp_path_factory: pytest.TempPathFactory) -> None:
    src, changes, build, n = YAML_READERS[reader]
    base = load_base(src, **changes)
    scratch = tmp_path_factory.mktemp("fuzz")

    @fuzz(n)
    @given(mutated_yaml(base))
    def one(mutation: tuple[str, list[str]]) -> None:
        text, _ = mutation
        d = Path(tempfile.mkdtemp(dir=scratch))
        f = d / src.name
        f.write_text(text)
        out = d / ("out.yaml" if reader in YAML_OUTPUT else "out.h5")
        _run(reader, build(f, scratch, out), [f, *INPUTS.get(reader, [])], None if reader in NO_OUTPUT else out)
        shutil.rmtree(d)

    one()


@pytest.mark.slow  # about 2 s an example: 3 examples under make test
def test_a_mutated_synthesis_config_ends_in_a_clean_exit(tmp_path_factory: pytest.TempPathFactory) -> None:
    base = load_base(PAPER / "synthesize_mbc.yaml", starts=1, sampling_budget=2000)
    scratch = tmp_path_factory.mktemp("fuzz")

    @fuzz(3)
    @given(mutated_yaml(base))
    def one(mutation: tuple[str, list[str]]) -> None:
        d = Path(tempfile.mkdtemp(dir=scratch))
        f = d / "synthesize_mbc.yaml"
        f.write_text(mutation[0])
        out = d / "out.h5"
        args = ["synthesize", "--model", str(PAPER / "model.yaml"), "--type", "mbc", "--config", str(f)]
        _run("synthesize_mbc.yaml (synthesize)", [*args, "--workers", "1", "--out", str(out)], [f], out)
        shutil.rmtree(d)

    one()


@pytest.mark.slow  # about 3 s an example (a tiny CMA-ES design): 3 examples under make test
@pytest.mark.parametrize("name", ["design_mbc.yaml", "design_lqr.yaml"])
def test_a_mutated_design_config_ends_in_a_clean_exit(name: str, tmp_path_factory: pytest.TempPathFactory) -> None:
    changes = {k.replace(".", "__"): _value(v) for k, v in (kv.split("=", 1) for kv in TINY_DESIGN)}
    base = load_base(PAPER / name, **changes)
    start = base.get("start", {})
    for key in ("controller", "synthesis"):  # paths beside the shipped config: absolute in the fuzz's folder
        if isinstance(start.get(key), str):
            start[key] = str(PAPER / start[key])
    scratch = tmp_path_factory.mktemp("fuzz")
    kind = "mbc" if "mbc" in name else "linear"

    @fuzz(3)
    @given(mutated_yaml(base))
    def one(mutation: tuple[str, list[str]]) -> None:
        d = Path(tempfile.mkdtemp(dir=scratch))
        f = d / name
        f.write_text(mutation[0])
        out = d / "out.h5"
        args = ["synthesize", "--model", str(PAPER / "model.yaml"), "--type", kind, "--objective", "viability"]
        _run(f"{name} (synthesize --objective viability)", [*args, "--config", str(f), "--out", str(out)], [f], out)
        shutil.rmtree(d)

    one()


@pytest.mark.slow  # about 1.7 s an example (a thigh-torso fit): 3 examples under make test
def test_a_mutated_thigh_torso_identification_config_ends_in_a_clean_exit(
    tmp_path_factory: pytest.TempPathFactory,
) -> None:
    base = load_base(IDENT / "thigh_torso.yaml")
    scratch = tmp_path_factory.mktemp("fuzz")
    data = DATA / "thigh_torso_excitation.h5"

    @fuzz(3)
    @given(mutated_yaml(base))
    def one(mutation: tuple[str, list[str]]) -> None:
        d = Path(tempfile.mkdtemp(dir=scratch))
        f = d / "thigh_torso.yaml"
        f.write_text(mutation[0])
        out = d / "out.h5"
        args = ["identify-thigh-torso", "--data", str(data), "--config", str(f), "--out", str(out)]
        _run("identify thigh_torso.yaml (identify-thigh-torso)", args, [f, data], out)
        shutil.rmtree(d)

    one()


def _value(text: str) -> object:
    import yaml

    return yaml.safe_load(text)


def test_a_mutated_savable_config_is_valid_or_one_config_error(tmp_path_factory: pytest.TempPathFactory) -> None:
    # config validation only: a savable cell is a trajectory optimisation of seconds
    base = load_base(PAPER / "savable.yaml")
    scratch = tmp_path_factory.mktemp("fuzz")

    @fuzz(30)
    @given(mutated_yaml(base))
    def one(mutation: tuple[str, list[str]]) -> None:
        f = scratch / "savable.yaml"
        f.write_text(mutation[0])
        problem = None
        try:
            with time_limit():
                config.load(SavableConfig, f)
        except ConfigError as exc:
            if str(f) not in str(exc) or "\n" in str(exc):
                problem = f"config error without the file, or on many lines: {exc}"
        except Exception as exc:
            problem = f"{type(exc).__name__}: {exc}"
        tally("savable.yaml (config load)", problem)
        assert problem is None

    one()


# -- identification data: HDF5 and CSV ------------------------------------------------------------


def _names(path: Path) -> tuple[list[str], list[str]]:
    names: list[str] = []
    with h5py.File(path, "r") as fh:
        fh.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
        attrs = list(fh.attrs)
    return names, attrs


def _fuzz_h5(
    reader: str, src: Path, build: Callable[[Path, Path], list[str]], n: int, scratch: Path, out_name: str = "out.h5"
) -> None:
    raw = src.read_bytes()
    names, attrs = _names(src)
    edits = st.one_of(
        byte_damage(len(raw)).map(lambda m: ("bytes", m)),
        h5_edit(names, attrs).map(lambda e: ("edits", e)),
    )

    @fuzz(n)
    @given(edits)
    def one(mutation: tuple[str, object]) -> None:
        d = Path(tempfile.mkdtemp(dir=scratch))
        f = d / src.name
        how, what = mutation
        with time_limit():
            if how == "bytes":
                f.write_bytes(damage(raw, what))  # type: ignore[arg-type]
            else:
                shutil.copy(src, f)
                apply_h5_edits(f, what)  # type: ignore[arg-type]
        out = d / out_name
        _run(reader, build(f, out), [f], out if out_name.endswith(".h5") else None)
        shutil.rmtree(d)

    one()


H5_READERS: dict[str, tuple[Path, Callable[[Path, Path], list[str]], int]] = {
    "ankle_load.h5 (identify-ankle)": (
        DATA / "ankle_load.h5",
        lambda f, out: ["identify-ankle", "--data", str(f), "--config", str(IDENT / "ankle.yaml"), "--out", str(out)],
        25,
    ),
    "shank_release.h5 (identify-shank)": (
        DATA / "shank_release.h5",
        lambda f, out: (
            [
                "identify-shank",
                "--data",
                str(f),
                "--ankle",
                str(PAPER / "ankle.yaml"),
                "--config",
                str(IDENT / "shank.yaml"),
                "--out",
                str(out),
            ]
        ),
        15,
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("reader", list(H5_READERS))
def test_a_damaged_identification_dataset_ends_in_a_clean_exit(
    reader: str, tmp_path_factory: pytest.TempPathFactory
) -> None:
    src, build, n = H5_READERS[reader]
    _fuzz_h5(reader, src, build, n, tmp_path_factory.mktemp("fuzz"))


@pytest.mark.slow  # about 1.7 s an example (a thigh-torso fit): 3 examples under make test
def test_a_damaged_thigh_torso_dataset_ends_in_a_clean_exit(tmp_path_factory: pytest.TempPathFactory) -> None:
    src = DATA / "thigh_torso_excitation.h5"

    def build(f: Path, out: Path) -> list[str]:
        return [
            "identify-thigh-torso",
            "--data",
            str(f),
            "--config",
            str(IDENT / "thigh_torso.yaml"),
            "--out",
            str(out),
        ]

    _fuzz_h5("thigh_torso_excitation.h5 (identify-thigh-torso)", src, build, 3, tmp_path_factory.mktemp("fuzz"))


CSV_CELLS = ["nan", "inf", "-inf", "", "abc", "1e308", "-1", "0", "1,5,5", ";", "1e-320"]


@st.composite
def mutated_csv(draw: st.DrawFn, text: str) -> str:
    lines = text.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["drop", "duplicate", "cell", "truncate", "header", "delimiter"]))
        i = draw(st.integers(0, len(lines) - 1)) if lines else 0
        if not lines:
            break
        if op == "drop":
            lines.pop(i)
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "cell":
            cells = lines[i].split(";")
            cells[draw(st.integers(0, len(cells) - 1))] = draw(st.sampled_from(CSV_CELLS))
            lines[i] = ";".join(cells)
        elif op == "truncate":
            keep = draw(st.integers(0, len(lines)))
            lines = lines[:keep]
        elif op == "header":
            lines[0] = draw(st.sampled_from(["", "Trial;Time [ms]", "Trial;Time [ms];Angle [deg];Angle [deg]"]))
        else:
            lines = [ln.replace(";", ",") for ln in lines]
    return "\n".join(lines) + "\n"


@pytest.mark.slow
def test_a_mutated_lab_csv_ends_in_a_clean_exit(tmp_path_factory: pytest.TempPathFactory) -> None:
    src = DATA / "shank_release_lab.csv"
    text = src.read_text()
    scratch = tmp_path_factory.mktemp("fuzz")

    @fuzz(20)
    @given(mutated_csv(text))
    def one(csv: str) -> None:
        d = Path(tempfile.mkdtemp(dir=scratch))
        f = d / src.name
        f.write_text(csv)
        out = d / "shank.h5"
        args = ["identify-shank", "--data", str(f), "--ankle", str(PAPER / "ankle.yaml")]
        args += ["--config", str(IDENT / "shank_lab_csv.yaml"), "--out", str(out)]
        _run("shank_release_lab.csv (identify-shank)", args, [f], out)
        shutil.rmtree(d)

    one()


# -- artefacts this tool writes: model HDF5, viability shards, synthesis and rig runs -------------


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One small artefact of each kind, written by the commands themselves."""
    d = tmp_path_factory.mktemp("written")
    out = {"model": d / "model.h5", "shard1": d / "v_1.h5", "shard2": d / "v_2.h5", "rig": d / "rig.h5"}
    ok = runner.invoke(app, _assemble_cmd("config")(PAPER / "assemble.yaml", d, out["model"]))
    assert ok.exit_code == 0, ok.output
    base = [
        "viability",
        "--model",
        str(PAPER / "model.yaml"),
        "--controller",
        str(PAPER / "mbc.yaml"),
        "--config",
        str(PAPER / "viability.yaml"),
        "--set",
        "duration_s=0.05",
        "--set",
        "grid.knee_points=2",
        "--set",
        "grid.hip_points=3",
        "--set",
        "chunk_cells=3",
        "--workers",
        "1",
    ]
    for k in (1, 2):
        ok = runner.invoke(app, [*base, "--shard", f"{k}/2", "--out", str(out[f"shard{k}"])])
        assert ok.exit_code == 0, ok.output
    ok = runner.invoke(app, _rig_cmd(None, RIG / "truth.yaml", out["rig"]))
    assert ok.exit_code == 0, ok.output
    return out


@pytest.mark.slow
def test_a_damaged_model_h5_ends_in_a_clean_exit(
    written: dict[str, Path], tmp_path_factory: pytest.TempPathFactory
) -> None:
    scratch = tmp_path_factory.mktemp("fuzz")
    sim = _short_sim(scratch)
    _fuzz_h5(
        "model.h5 (simulate)",
        written["model"],
        lambda f, out: _simulate(f, PAPER / "mbc.yaml", sim, out),
        20,
        scratch,
    )


@pytest.mark.slow
def test_a_damaged_viability_shard_ends_in_a_clean_merge(
    written: dict[str, Path], tmp_path_factory: pytest.TempPathFactory
) -> None:
    other = written["shard2"]
    _fuzz_h5(
        "viability shard (merge)",
        written["shard1"],
        lambda f, out: ["merge", str(f), str(other), "--out", str(out)],
        25,
        tmp_path_factory.mktemp("fuzz"),
    )


def test_a_damaged_rig_run_ends_in_a_clean_info(
    written: dict[str, Path], tmp_path_factory: pytest.TempPathFactory
) -> None:
    _fuzz_h5(
        "rig run (info)",
        written["rig"],
        lambda f, out: ["info", str(f)],
        15,
        tmp_path_factory.mktemp("fuzz"),
        out_name="-",
    )


# -- synthesis and design artefacts, a partial map, robustness and savable shards -----------------

#: a design of 2 x 2 cells over 0.5 s, two generations of four: about 3 s
TINY_DESIGN = ["grid.knee_points=2", "grid.hip_points=2", "duration_s=0.5", "cma.max_generations=2"]
TINY_DESIGN += ["cma.popsize=4", "cma.restarts=0", "pareto.enabled=false", "held_out.enabled=false"]
#: a savable map of 2 x 2 cells over 0.5 s on a coarse mesh, one cell a chunk: about 0.3 s a cell
TINY_SAVABLE = ["grid.knee_points=2", "grid.hip_points=2", "chunk_cells=1", "duration_s=0.5"]
TINY_SAVABLE += ["collocation.intervals=6", "collocation.degree=2", "collocation.first_interval_s=0.05"]
#: the partial map's config: 2 x 4 cells in chunks of 2, cut after 2 of its 4 chunks
PARTIAL_SETS = ["duration_s=0.05", "grid.knee_points=2", "grid.hip_points=4", "chunk_cells=2"]


def _sets(values: list[str]) -> list[str]:
    return [a for kv in values for a in ("--set", kv)]


def _ok(args: list[str]) -> None:
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output


@pytest.fixture(scope="module")
def synthesis_h5(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A pole-placement synthesis artefact and a tiny design artefact, as synthesize writes them."""
    d = tmp_path_factory.mktemp("synthesis")
    out = {"synthesis": d / "synth.h5", "design": d / "design.h5"}
    args = ["synthesize", "--model", str(PAPER / "model.yaml"), "--type", "mbc"]
    pole = _sets(["starts=1", "sampling_budget=2000"])
    _ok(
        [*args, "--config", str(PAPER / "synthesize_mbc.yaml"), *pole, "--workers", "1", "--out", str(out["synthesis"])]
    )
    design = ["--objective", "viability", "--config", str(PAPER / "design_mbc.yaml"), *_sets(TINY_DESIGN)]
    _ok([*args, *design, "--out", str(out["design"])])
    return out


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["synthesis", "design"])
def test_a_damaged_synthesis_artefact_ends_in_a_clean_exit_as_a_controller(
    kind: str, synthesis_h5: dict[str, Path], tmp_path_factory: pytest.TempPathFactory
) -> None:
    scratch = tmp_path_factory.mktemp("fuzz")
    sim = _short_sim(scratch)
    _fuzz_h5(
        f"{kind} artefact (simulate --controller)",
        synthesis_h5[kind],
        lambda f, out: _simulate(PAPER / "model.yaml", f, sim, out),
        15,
        scratch,
    )


def test_a_damaged_synthesis_artefact_ends_in_a_clean_info(
    synthesis_h5: dict[str, Path], tmp_path_factory: pytest.TempPathFactory
) -> None:
    _fuzz_h5(
        "synthesis artefact (info)",
        synthesis_h5["synthesis"],
        lambda f, out: ["info", str(f)],
        10,
        tmp_path_factory.mktemp("fuzz"),
        out_name="-",
    )


def _viability_args(sets: list[str]) -> list[str]:
    args = ["viability", "--model", str(PAPER / "model.yaml"), "--controller", str(PAPER / "mbc.yaml")]
    return [*args, "--config", str(PAPER / "viability.yaml"), *_sets(sets), "--workers", "1"]


@pytest.fixture(scope="module")
def partial_map(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A viability run's partial file: 2 of its 4 chunks done, as an interrupted run leaves it."""
    d = tmp_path_factory.mktemp("partial")

    def cut(done: int, total: int) -> None:
        if 2 <= done < total:
            raise KeyboardInterrupt  # what Ctrl-C does between chunks

    res = runner.invoke(app, [*_viability_args(PARTIAL_SETS), "--out", str(d / "map.h5")])
    assert res.exit_code == 0, res.output  # the whole run works; now the interrupted one
    from orthosis_cli.errors import InterruptedRunError
    from orthosis_cli.jobs import viability as job

    with pytest.raises(InterruptedRunError):
        job.run(
            PAPER / "model.yaml",
            PAPER / "mbc.yaml",
            d / "cut.h5",
            config=PAPER / "viability.yaml",
            sets=PARTIAL_SETS,
            workers=1,
            progress=cut,
        )
    part = d / "cut.partial.h5"
    assert part.exists()
    return part


@pytest.mark.slow
def test_a_damaged_partial_map_ends_in_a_clean_resume(
    partial_map: Path, tmp_path_factory: pytest.TempPathFactory
) -> None:
    # the damaged copy takes the partial file's name beside the output, where --resume looks for it
    _fuzz_h5(
        "viability partial file (viability --resume)",
        partial_map,
        lambda f, out: [*_viability_args(PARTIAL_SETS), "--out", str(out), "--resume"],
        20,
        tmp_path_factory.mktemp("fuzz"),
        out_name="cut.h5",
    )


@pytest.fixture(scope="module")
def shards(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, Path]]:
    """The two shards of a small robustness run and of a tiny savable map, as the commands write them."""
    d = tmp_path_factory.mktemp("shards")
    rob = ["robustness", "--model", str(PAPER / "model.yaml"), "--controller", str(PAPER / "mbc.yaml")]
    rob += ["--config", str(PAPER / "robustness.yaml"), "--set", "duration_s=0.05", "--workers", "1"]
    sav = [
        "savable",
        "--model",
        str(PAPER / "model.yaml"),
        "--config",
        str(PAPER / "savable.yaml"),
        *_sets(TINY_SAVABLE),
    ]
    out: dict[str, tuple[Path, Path]] = {}
    for name, args in (("robustness", rob), ("savable", sav)):
        pair = (d / f"{name}_1.h5", d / f"{name}_2.h5")
        for k, p in enumerate(pair, start=1):
            _ok([*args, "--shard", f"{k}/2", "--out", str(p)])
        out[name] = pair
    return out


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["robustness", "savable"])
def test_a_damaged_shard_ends_in_a_clean_merge(
    kind: str, shards: dict[str, tuple[Path, Path]], tmp_path_factory: pytest.TempPathFactory
) -> None:
    first, other = shards[kind]
    _fuzz_h5(
        f"{kind} shard (merge)",
        first,
        lambda f, out: ["merge", str(f), str(other), "--out", str(out)],
        15,
        tmp_path_factory.mktemp("fuzz"),
    )
