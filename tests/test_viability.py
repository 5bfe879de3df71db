"""Viability maps: classification identity, shards + merge, resume, executors, the artefact, bad input."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from orthosis_cli.artefacts import VIABILITY_KIND, Provenance
from orthosis_cli.cli.app import app
from orthosis_cli.config import dump_yaml
from orthosis_cli.control.controllers import Controller, load_controller, read_spec, spec_to_mapping
from orthosis_cli.errors import ConfigError, InterruptedRunError, OutputExistsError
from orthosis_cli.model import Model
from orthosis_cli.parallel import LocalExecutor, SerialExecutor, ThreadExecutor
from orthosis_cli.shards import partial_path, shard_chunks
from orthosis_cli.sim import viability as vb
from orthosis_cli.sim import viability_store as vs

runner = CliRunner()
DATASETS = ("outcome", *vb.CELL_DATASETS, "chunk_done", "knee_deg", "hip_deg")

#: a small, quick map: 5 x 5 cells, 1 s, 7 chunks of 4 cells
SMALL = vb.ViabilityConfig(
    grid=vb.GridConfig(knee_deg=(-30.0, 0.0), hip_deg=(-20.0, 60.0), knee_points=5, hip_points=5),
    duration_s=1.0,
    chunk_cells=4,
)


def _grid(cfg: vb.ViabilityConfig) -> tuple[np.ndarray, np.ndarray]:
    k, h = cfg.grid.axes()
    K, H = np.meshgrid(k, h)
    return K.ravel(), H.ravel()


def _ctl(model: Model, paper_dir: Path, name: str = "mbc") -> tuple[Controller, str]:
    spec = read_spec(paper_dir / f"{name}.yaml")
    return load_controller(paper_dir / f"{name}.yaml", model), dump_yaml(spec_to_mapping(spec))


def _run(model: Model, paper_dir: Path, out: Path, cfg: vb.ViabilityConfig = SMALL, **kw: object) -> vs.ViabilityRun:
    ctl, yaml_text = _ctl(model, paper_dir)
    prov = Provenance(kind=VIABILITY_KIND, config_yaml=dump_yaml(cfg))
    return vs.run(model, ctl, cfg, out, prov, controller_yaml=yaml_text, **kw)  # type: ignore[arg-type]


def _read(path: Path) -> dict[str, np.ndarray]:
    with h5py.File(path, "r") as fh:
        return {k: fh[k][()] for k in DATASETS}


def _assert_bitwise_equal(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    for k in DATASETS:
        assert a[k].dtype == b[k].dtype, k
        assert a[k].tobytes() == b[k].tobytes(), k


def _reference_in_halves(model: Model, ctl: object, cfg: vb.ViabilityConfig, K: np.ndarray, H: np.ndarray) -> dict:
    """``reference_cells`` at DOP853 1e-9, its cells split over two processes (the reference is per cell)."""
    from concurrent.futures import ProcessPoolExecutor
    from functools import partial

    ref = partial(vb.reference_cells, model, ctl, cfg, method="DOP853", rtol=1e-9, atol=1e-9)
    half = K.size // 2
    with ProcessPoolExecutor(2) as ex:
        parts = list(ex.map(ref, (K[:half], K[half:]), (H[:half], H[half:])))
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def _identity(model: Model, paper_dir: Path, name: str, n: int) -> None:
    cfg = replace(vb.ViabilityConfig(), grid=replace(vb.GridConfig(), knee_points=n, hip_points=n))
    ctl, _ = _ctl(model, paper_dir, name)
    K, H = _grid(cfg)
    fast = vb.compute_cells(model, ctl, cfg, K, H)
    ref = _reference_in_halves(model, ctl, cfg, K, H)
    np.testing.assert_array_equal(fast["outcome"], ref["outcome"])
    assert len(set(fast["outcome"].tolist())) >= 2  # the grid exercises more than one outcome
    # states agree to ~1e-5 deg; torques at the fast initial transient to ~1e-4 relative
    np.testing.assert_allclose(fast["peak_torque_nm"], ref["peak_torque_nm"], rtol=1e-3)
    np.testing.assert_allclose(fast["settling_time_s"], ref["settling_time_s"], atol=2e-3)
    # the peak knee/hip speed, sampled every step on both paths
    np.testing.assert_allclose(fast["peak_speed_deg_s"], ref["peak_speed_deg_s"], rtol=1e-3)


@pytest.mark.slow
def test_engine_classifications_equal_tight_tolerance_adaptive_integration_21x21_mbc(
    model: Model, paper_dir: Path
) -> None:
    # full 5 s horizon over the default region; the benchmark repeats this for both controllers at rtol 1e-10
    _identity(model, paper_dir, "mbc", 21)


@pytest.mark.reference
def test_engine_classifications_equal_tight_tolerance_adaptive_integration_7x7_lqr(
    model: Model, paper_dir: Path
) -> None:
    _identity(model, paper_dir, "lqr", 7)


@pytest.mark.parametrize("name", ["mbc", "lqr"])
def test_early_stopping_changes_no_cell_on_a_21x21_grid(model: Model, paper_dir: Path, name: str) -> None:
    cfg = replace(vb.ViabilityConfig(), grid=replace(vb.GridConfig(), knee_points=21, hip_points=21))
    full = replace(cfg, engine=replace(cfg.engine, early_stop=False))
    ctl, _ = _ctl(model, paper_dir, name)
    K, H = _grid(cfg)
    a = vb.compute_cells(model, ctl, cfg, K, H)
    b = vb.compute_cells(model, ctl, full, K, H)
    for k in ("outcome", *vb.CELL_DATASETS):
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_destabilised_and_no_balance_cells_are_classified(model: Model, paper_dir: Path) -> None:
    cfg = replace(SMALL, duration_s=3.0)
    passive = load_controller(paper_dir / "passive.yaml", model)
    res = vb.compute_cells(model, passive, cfg, np.array([-20.0, -90.0]), np.array([30.0, 0.0]))
    assert res["outcome"].tolist() == [vb.DESTABILISED, vb.NO_IC]
    assert np.isnan(res["settling_time_s"]).all()
    assert np.isnan(res["peak_torque_nm"][1])


def test_shards_merge_equal_unsharded_bit_for_bit(model: Model, paper_dir: Path, tmp_path: Path) -> None:
    whole = tmp_path / "whole.h5"
    _run(model, paper_dir, whole)
    shards = []
    for k in (1, 2, 3):
        sp = tmp_path / f"s{k}.h5"
        r = _run(model, paper_dir, sp, shard=(k, 3))
        assert r.chunks_total == len(shard_chunks(7, (k, 3)))
        shards.append(sp)
    merged = tmp_path / "merged.h5"
    vs.merge(list(reversed(shards)), merged, Provenance(kind=VIABILITY_KIND))
    _assert_bitwise_equal(_read(merged), _read(whole))
    with h5py.File(merged, "r") as a, h5py.File(whole, "r") as b:
        assert dict(a["fractions"].attrs) == dict(b["fractions"].attrs)
        for key in ("grid_sha256", "config_sha256", "model_sha256", "controller_sha256"):
            assert a.attrs[key] == b.attrs[key]
        assert a.attrs["config"] == b.attrs["config"]


def test_merge_refuses_shards_of_different_maps_missing_or_overlapping(
    model: Model, paper_dir: Path, tmp_path: Path
) -> None:
    s1, s2 = tmp_path / "s1.h5", tmp_path / "s2.h5"
    _run(model, paper_dir, s1, shard=(1, 2))
    _run(model, paper_dir, s2, shard=(2, 2))
    other = tmp_path / "other.h5"
    _run(model, paper_dir, other, cfg=replace(SMALL, duration_s=0.5), shard=(2, 2))
    prov = Provenance(kind=VIABILITY_KIND)
    with pytest.raises(ConfigError, match=r"shard of a different map \(its config differs"):
        vs.merge([s1, other], tmp_path / "m.h5", prov)
    with pytest.raises(ConfigError, match="shards missing: 2/2"):
        vs.merge([s1], tmp_path / "m.h5", prov)
    with pytest.raises(ConfigError, match="overlaps"):
        vs.merge([s1, s2, s1], tmp_path / "m.h5", prov)
    mlqr = tmp_path / "lqr.h5"
    ctl, yaml_text = _ctl(model, paper_dir, "lqr")
    vs.run(model, ctl, SMALL, mlqr, prov, controller_yaml=yaml_text, shard=(2, 2))
    with pytest.raises(ConfigError, match="its controller differs"):
        vs.merge([s1, mlqr], tmp_path / "m.h5", prov)
    assert not (tmp_path / "m.h5").exists()


def test_resume_after_interruption_equals_uninterrupted_run(model: Model, paper_dir: Path, tmp_path: Path) -> None:
    whole = tmp_path / "whole.h5"
    _run(model, paper_dir, whole)
    out = tmp_path / "map.h5"
    part = partial_path(out)
    with pytest.raises(InterruptedRunError, match="3 of 7 chunks kept"):
        _run(model, paper_dir, out, stop_after=3)
    assert part.exists() and not out.exists()
    with h5py.File(part, "r") as fh:
        assert not fh.attrs["complete"]
        assert int(fh["chunk_done"][()].sum()) == 3
    with pytest.raises(OutputExistsError, match="pass --resume"):
        _run(model, paper_dir, out)
    with pytest.raises(ConfigError, match="cannot resume, the config differs"):
        _run(model, paper_dir, out, cfg=replace(SMALL, duration_s=0.5), resume=True)
    r = _run(model, paper_dir, out, resume=True)
    assert r.chunks_run == 4
    assert out.exists() and not part.exists()
    _assert_bitwise_equal(_read(out), _read(whole))


@pytest.mark.slow
def test_local_processes_equal_in_process_run(model: Model, paper_dir: Path, tmp_path: Path) -> None:
    serial, pooled = tmp_path / "a.h5", tmp_path / "b.h5"
    _run(model, paper_dir, serial, executor=SerialExecutor())
    with LocalExecutor(2) as ex:
        _run(model, paper_dir, pooled, executor=ex)
    _assert_bitwise_equal(_read(pooled), _read(serial))


def test_local_threads_equal_in_process_run(model: Model, paper_dir: Path, tmp_path: Path) -> None:
    serial, threaded = tmp_path / "a.h5", tmp_path / "b.h5"
    _run(model, paper_dir, serial, executor=SerialExecutor())
    with ThreadExecutor(3) as ex:
        _run(model, paper_dir, threaded, executor=ex)
    _assert_bitwise_equal(_read(threaded), _read(serial))


def test_dask_local_cluster_equals_local_run(model: Model, paper_dir: Path, tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed", reason="needs the 'cluster' extra")
    from orthosis_cli.parallel import DaskExecutor

    local = tmp_path / "local.h5"
    _run(model, paper_dir, local)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cl:
        ex = DaskExecutor(cl.scheduler_address)
        try:
            _run(model, paper_dir, tmp_path / "dask.h5", executor=ex)
        finally:
            ex.close()
    _assert_bitwise_equal(_read(tmp_path / "dask.h5"), _read(local))


def test_cli_viability_writes_the_map_and_prints_fractions(tmp_path: Path, paper_dir: Path) -> None:
    out = tmp_path / "map.h5"
    args = [
        "viability",
        "-m",
        str(paper_dir / "model.yaml"),
        "--controller",
        str(paper_dir / "lqr.yaml"),
        "--config",
        str(paper_dir / "viability.yaml"),
        "--set",
        "grid.knee_points=4",
        "--set",
        "grid.hip_points=3",
        "--set",
        "duration_s=1.0",
        "--workers",
        "1",
        "--out",
        str(out),
        "--json",
    ]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert set(d["fractions"]) == set(vb.OUTCOME_NAMES)
    assert sum(d["fractions"].values()) == pytest.approx(1.0)
    with h5py.File(out, "r") as fh:
        assert fh.attrs["kind"] == "orthosis/viability"
        assert bool(fh.attrs["complete"])
        assert fh["outcome"].shape == (3, 4) and fh["outcome"].dtype == np.int8
        assert json.loads(fh["outcome"].attrs["names"]) == list(vb.OUTCOME_NAMES)
        assert fh["knee_deg"][()].tolist() == [-30.0, -20.0, -10.0, 0.0]
        assert fh["hip_deg"][()].tolist() == [-20.0, 20.0, 60.0]
        assert fh["peak_torque_nm"].shape == fh["settling_time_s"].shape == (3, 4)
        o = fh["outcome"][()]
        for code, name in enumerate(vb.OUTCOME_NAMES):
            assert fh["fractions"].attrs[name] == pytest.approx(np.mean(o == code))
            assert d["fractions"][name] == pytest.approx(np.mean(o == code))
    again = runner.invoke(app, args)
    assert again.exit_code != 0 and "output exists" in again.output


def test_a_speed_limit_turns_exactly_the_viable_cells_faster_than_it_into_failures(
    tmp_path: Path, paper_dir: Path
) -> None:
    # 250 deg/s, below the actuators' 480, so that the coarse map has viable cells on both sides of it
    def viability(name: str, *sets: str) -> dict:
        extra = [a for s in sets for a in ("--set", s)]
        args = ["viability", "-m", str(paper_dir / "model.yaml"), "--controller", str(paper_dir / "mbc.yaml")]
        args += ["--config", str(paper_dir / "viability.yaml"), "--set", "grid.knee_points=5"]
        args += ["--set", "grid.hip_points=9", *extra, "--workers", "1", "--out", str(tmp_path / name), "--json"]
        res = runner.invoke(app, args)
        assert res.exit_code == 0, res.output
        return json.loads(res.stdout)

    free, limited = viability("free.h5"), viability("limited.h5", "judging.speed_limit_deg_s=250")
    a, b = vs.read_map(tmp_path / "free.h5"), vs.read_map(tmp_path / "limited.h5")
    np.testing.assert_array_equal(a.maps["peak_speed_deg_s"], b.maps["peak_speed_deg_s"])
    fast = (a.outcome == vb.VIABLE) & (a.maps["peak_speed_deg_s"] > 250.0)
    assert 0 < fast.sum() < (a.outcome == vb.VIABLE).sum()
    np.testing.assert_array_equal(b.outcome[fast], vb.OVER_SPEED)
    np.testing.assert_array_equal(b.outcome[~fast], a.outcome[~fast])
    assert limited["fractions"]["speed_limit"] == pytest.approx(fast.mean())
    assert free["speed"]["limit_deg_s"] == 480.0
    viable_peak = a.maps["peak_speed_deg_s"][a.outcome == vb.VIABLE]
    assert free["speed"]["viable_peak_deg_s"] == pytest.approx(viable_peak.max())
    assert free["speed"]["viable_over_limit"] == int((viable_peak > 480.0).sum())


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--shard", "3/2"], "--shard '3/2': expected K/N"),
        (["--set", "grid.knee_deg=[0, -30]"], "grid.knee_deg: expected [low, high]"),
        (["--set", "chunk_cells=0"], "chunk_cells: must be at least 1"),
        (["--set", "engine.dt_s=0.003"], "duration_s: must be a whole number of steps"),
        (["--workers", "0"], "--workers"),
    ],
)
def test_cli_viability_bad_input_one_line_no_output(
    tmp_path: Path, paper_dir: Path, extra: list[str], message: str
) -> None:
    out = tmp_path / "map.h5"
    res = runner.invoke(
        app,
        [
            "viability",
            "-m",
            str(paper_dir / "model.yaml"),
            "--controller",
            str(paper_dir / "mbc.yaml"),
            *extra,
            "--out",
            str(out),
        ],
    )
    assert res.exit_code != 0
    assert message in res.output
    assert list(tmp_path.iterdir()) == []


def test_cli_merge_refuses_a_trajectory_file(tmp_path: Path, paper_dir: Path) -> None:
    traj = tmp_path / "t.h5"
    r = runner.invoke(
        app,
        [
            "simulate",
            "-m",
            str(paper_dir / "model.yaml"),
            "--controller",
            str(paper_dir / "passive.yaml"),
            "--set",
            "duration_s=0.01",
            "--out",
            str(traj),
        ],
    )
    assert r.exit_code == 0, r.output
    res = runner.invoke(app, ["merge", str(traj), "--out", str(tmp_path / "m.h5")])
    assert res.exit_code != 0
    assert "is of kind orthosis/trajectory, expected orthosis/viability" in res.output
    assert not (tmp_path / "m.h5").exists()


@pytest.mark.slow
def test_cli_shards_then_merge_and_plot(tmp_path: Path, paper_dir: Path) -> None:
    base = ["viability", "-m", str(paper_dir / "model.yaml"), "--controller", str(paper_dir / "mbc.yaml")]
    base += ["--set", "grid.knee_points=3", "--set", "grid.hip_points=3", "--set", "duration_s=0.5"]
    base += ["--set", "chunk_cells=2", "-j", "1"]
    for k in (1, 2):
        r = runner.invoke(app, [*base, "--shard", f"{k}/2", "--out", str(tmp_path / f"s{k}.h5")])
        assert r.exit_code == 0, r.output
    merge_args = ["merge", str(tmp_path / "s1.h5"), str(tmp_path / "s2.h5"), "--out", str(tmp_path / "m.h5")]
    r = runner.invoke(app, [*merge_args, "--plot", str(tmp_path / "m.png")])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, [*base, "--out", str(tmp_path / "w.h5"), "--plot", str(tmp_path / "w.png")])
    assert r.exit_code == 0, r.output
    a, b = _read(tmp_path / "m.h5"), _read(tmp_path / "w.h5")
    _assert_bitwise_equal(a, b)
    assert (tmp_path / "w.png").stat().st_size > 5_000
    assert (tmp_path / "m.png").stat().st_size > 5_000


@pytest.mark.slow
def test_default_grid_matches_the_papers_qualitative_claims(model: Model, paper_dir: Path) -> None:
    # Sect. 4.2: no cell destabilises; peak torques over the map about 19 Nm (MBC) and 23 Nm (LQR);
    # the LQR's peak torque is mainly a function of the initial hip angle
    cfg = vb.ViabilityConfig()
    K, H = _grid(cfg)
    shape = (cfg.grid.hip_points, cfg.grid.knee_points)
    peaks = {}
    for name in ("mbc", "lqr"):
        ctl, _ = _ctl(model, paper_dir, name)
        res = vb.compute_cells(model, ctl, cfg, K, H)
        assert not np.any(res["outcome"] == vb.DESTABILISED), name
        assert not np.any(res["outcome"] == vb.NO_IC), name
        peaks[name] = res["peak_torque_nm"].reshape(shape)
    assert np.nanmax(peaks["mbc"]) == pytest.approx(19.0, abs=1.0)
    assert np.nanmax(peaks["lqr"]) == pytest.approx(23.0, abs=1.0)
    lqr = peaks["lqr"]
    along_knee = np.nanmean(np.nanstd(lqr, axis=1))  # spread within a row (fixed hip)
    along_hip = np.nanmean(np.nanstd(lqr, axis=0))  # spread within a column (fixed knee)
    assert along_knee < 0.2 * along_hip
    mbc = peaks["mbc"]
    assert np.nanmean(np.nanstd(mbc, axis=1)) > 0.3 * np.nanmean(np.nanstd(mbc, axis=0))  # MBC: both angles
