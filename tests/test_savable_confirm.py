"""Confirmed infeasibility: a map's infeasible cells solved again from neighbours' optima and controllers' runs."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from orthosis_cli.cli.app import app
from orthosis_cli.config import from_mapping
from orthosis_cli.control.controllers import load_controller
from orthosis_cli.model import Model
from orthosis_cli.savable import confirm
from orthosis_cli.savable.cells import CELL_DATASETS, INFEASIBLE_CODE, SAVABLE, solve_cell
from orthosis_cli.savable.config import SavableConfig
from orthosis_cli.savable.refine import on_mesh
from orthosis_cli.savable.store import read_savable
from orthosis_cli.savable.transcription import Transcription
from orthosis_cli.sim.viability import initial_states

runner = CliRunner()


def _flat(tr: Transcription, X0: np.ndarray, codes: list[int]) -> dict[str, np.ndarray]:
    """A first pass's flat results: each cell solved, then its outcome replaced by ``codes``."""
    n, npts = X0.shape[0], tr.n + 1
    flat: dict[str, np.ndarray] = {k: np.zeros(n) for k in CELL_DATASETS}
    flat |= {"outcome": np.array(codes, dtype=np.int8), "solver_status": np.zeros(n, dtype=np.int8)}
    flat |= {"x": np.full((n, npts, 6), np.nan), "u": np.full((n, npts, 2), np.nan)}
    for c in range(n):
        if codes[c] == SAVABLE:
            code, sol, *_ = solve_cell(tr, X0[c], None)
            assert code == SAVABLE
            flat["x"][c], flat["u"][c] = on_mesh(sol, tr.t)
    return flat


@pytest.mark.slow
def test_an_infeasible_verdict_beside_a_savable_optimum_is_solved_again_from_it(model: Model) -> None:
    # two starts near upright, both savable; the second's verdict is made "infeasible" as IPOPT might have
    # called it from a poor guess: confirming it from its neighbour's optimum finds it savable
    cfg = from_mapping(SavableConfig, {})
    tr = Transcription(model, cfg)
    X0 = initial_states(model, np.array([-10.0, -5.0]), np.array([10.0, 10.0]))
    flat = _flat(tr, X0, [SAVABLE, INFEASIBLE_CODE])
    todo = confirm.tasks(model, cfg, X0, flat, (1, 2), tr.t, {})
    assert len(todo) == 1 and todo[0].cell == 1
    assert [s.source for s in todo[0].starts] == [confirm.FROM_NEIGHBOUR]
    _, r = confirm.confirm_cell(todo[0])
    assert r["outcome"] == SAVABLE and r["confirmation"] == confirm.FROM_NEIGHBOUR
    counts = confirm.apply(flat, [(todo[0], r)], tr.t)
    assert flat["outcome"].tolist() == [SAVABLE, SAVABLE]
    assert flat["confirmation"].tolist() == [confirm.NOT_INFEASIBLE, confirm.FROM_NEIGHBOUR]
    assert np.isfinite(flat["x"][1]).all() and flat["effort_nm2s"][1] > 0
    assert counts["savable_from_neighbour"] == 1 and counts["cells"] == 1 and counts["starts"] == 1


def test_the_controller_whose_run_stays_viable_longest_gives_the_start(model: Model, paper_dir: Path) -> None:
    cfg = from_mapping(SavableConfig, {})
    x0 = initial_states(model, np.array([-10.0]), np.array([20.0]))[0]
    ctls = {
        "passive": load_controller(paper_dir / "passive.yaml", model),
        "mbc": load_controller(paper_dir / "mbc.yaml", model),
    }
    start = confirm.controller_start(model, cfg, ctls, x0)
    assert start is not None and start.source == confirm.FROM_CONTROLLER
    assert start.label.startswith("mbc") and f"viable {cfg.duration_s:.2f} s" in start.label
    assert start.t[-1] == pytest.approx(cfg.duration_s) and start.x.shape == (start.t.size, 6)
    np.testing.assert_allclose(start.x[0], x0)
    assert np.abs(start.u).max() <= cfg.torque_limit_nm + 1e-9  # the run is saturated at the limit
    # the passive orthosis falls: it stays viable for less of the horizon
    alone = confirm.controller_start(model, cfg, {"passive": ctls["passive"]}, x0)
    assert alone is not None and float(alone.label.split("viable ")[1].split(" s")[0]) < cfg.duration_s


@pytest.mark.slow
def test_a_start_nothing_within_the_limit_saves_stays_infeasible_and_is_marked_confirmed(
    model: Model, paper_dir: Path
) -> None:
    cfg = from_mapping(SavableConfig, {"torque_limit_nm": 2.0, "confirm": {"max_iter": 200}})
    tr = Transcription(model, cfg)
    X0 = initial_states(model, np.array([-25.0]), np.array([40.0]))
    flat = _flat(tr, X0, [INFEASIBLE_CODE])
    todo = confirm.tasks(model, cfg, X0, flat, (1, 1), tr.t, {"mbc": load_controller(paper_dir / "mbc.yaml", model)})
    assert len(todo) == 1 and [s.source for s in todo[0].starts] == [confirm.FROM_CONTROLLER]
    _, r = confirm.confirm_cell(todo[0])
    assert r["outcome"] == INFEASIBLE_CODE and r["confirmation"] == confirm.CONFIRMED
    confirm.apply(flat, [(todo[0], r)], tr.t)
    assert flat["confirmation"].tolist() == [confirm.CONFIRMED]


@pytest.mark.slow
def test_the_command_confirms_a_whole_map_the_same_on_one_and_two_workers(paper_dir: Path, tmp_path: Path) -> None:
    # two cells across the edge of the savable region at hip 60 deg: the first pass calls knee -7.5 infeasible,
    # next to the savable knee -15
    base = ["savable", "--model", str(paper_dir / "model.yaml"), "--config", str(paper_dir / "savable.yaml")]
    base += ["--set", "grid.knee_points=2", "--set", "grid.hip_points=1", "--set", "grid.knee_deg=[-15.0,-7.5]"]
    base += ["--set", "grid.hip_deg=[60.0,60.0]", "--set", "chunk_cells=1", "--set", "confirm.max_iter=200"]
    base += ["--confirm-with", str(paper_dir / "mbc.yaml")]
    maps = []
    for w in (1, 2):
        out = tmp_path / f"w{w}.h5"
        r = runner.invoke(app, [*base, "--workers", str(w), "--out", str(out), "--json"])
        assert r.exit_code == 0, r.output
        d = json.loads(r.stdout)
        maps.append((read_savable(out), d))
    (a, da), (b, db) = maps
    assert a.confirmation is not None and a.confirmation.shape == a.outcome.shape
    np.testing.assert_array_equal(a.outcome, b.outcome)
    np.testing.assert_array_equal(a.confirmation, b.confirmation)
    assert da["confirmation"] == db["confirmation"]
    c = da["confirmation"]
    first_pass_infeasible = c["cells"] + c["no_other_start"]
    assert first_pass_infeasible >= 1, "the row must hold a cell the first pass calls infeasible"
    assert sum(c[k] for k in confirm.CONFIRMATION_NAMES[1:]) == first_pass_infeasible
    assert (a.confirmation != confirm.NOT_INFEASIBLE).sum() == first_pass_infeasible
    with h5py.File(tmp_path / "w1.h5") as fh:
        assert json.loads(fh["confirmation"].attrs["names"]) == list(confirm.CONFIRMATION_NAMES)
        assert bool(fh.attrs["confirmed"])


def test_confirm_with_a_file_that_is_no_controller_is_one_line_before_any_work(paper_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "s.h5"
    args = ["savable", "--model", str(paper_dir / "model.yaml"), "--out", str(out), "--workers", "1"]
    r = runner.invoke(app, [*args, "--confirm-with", str(paper_dir / "savable.yaml")])
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "savable.yaml" in lines[0], r.output
    assert not out.exists()


def test_bad_confirm_settings_are_refused_naming_the_key() -> None:
    with pytest.raises(ValueError, match=r"confirm\.max_iter"):
        from_mapping(SavableConfig, {"confirm": {"max_iter": 0}})
    assert replace(from_mapping(SavableConfig, {}).confirm, neighbours=False).max_iter == 500
