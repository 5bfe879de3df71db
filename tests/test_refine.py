"""Mesh refinement driven by the replay: the intervals the replay rejects are halved and the problem solved again."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orthosis_cli.config import load
from orthosis_cli.model import Model
from orthosis_cli.plan import trajectory
from orthosis_cli.plan.config import PlanConfig
from orthosis_cli.savable.refine import on_mesh, refine, split
from orthosis_cli.savable.replay import replay
from orthosis_cli.savable.transcription import Transcription


def test_splitting_halves_the_named_intervals_and_keeps_every_old_boundary() -> None:
    mesh = np.array([0.0, 0.1, 0.3, 0.7, 1.5])
    finer = split(mesh, (1, 3, 1))
    np.testing.assert_array_equal(finer, [0.0, 0.1, 0.2, 0.3, 0.7, 1.1, 1.5])
    assert np.isin(mesh, finer).all()


@pytest.fixture(scope="module")
def rejected(paper_dir: Path, model: Model) -> tuple[Transcription, np.ndarray, object, object, object]:
    """Plan level 1 at knee -7.5, hip 20 deg: an optimum whose interval 20 ends 0.12 deg from its replay.

    Without the speed bound: with it (never active there: 99 deg/s at most) IPOPT takes another path
    and that optimum passes its replay, so the case no longer exercises refinement.
    """
    cfg = load(PlanConfig, paper_dir / "plan.yaml", ["speed_limit_deg_s=null"])
    scfg = cfg.savable()
    tr = Transcription(model, scfg)
    x0 = trajectory.start_state(model, -7.5, 20.0)
    margins = cfg.margins[0].margins()
    sol = tr.solve(x0, None, margins=margins)
    assert sol.succeeded, sol.status
    return tr, x0, sol, replay(model, scfg, sol), margins


def test_the_replay_names_the_intervals_that_fail_it(rejected: tuple) -> None:
    tr, _, _, rep, _ = rejected
    assert not rep.passed and rep.max_defect_deg > tr.cfg.replay.defect_deg
    assert rep.bad_intervals and all(0 <= k < tr.n for k in rep.bad_intervals)
    assert len(rep.bad_intervals) < tr.n // 4  # a local failure, not the whole mesh


def test_the_rejected_optimum_written_on_the_finer_mesh_is_the_same_motion(rejected: tuple) -> None:
    tr, _, sol, rep, _ = rejected
    finer = Transcription(tr.model, tr.cfg, split(tr.t, rep.bad_intervals))
    w = finer.guess_refined(tr, sol)
    from dataclasses import replace

    on_finer = replace(sol, w=w, t=finer.t)
    times = np.linspace(0.0, tr.t[-1], 301)
    # the polynomials of the kept intervals are the coarse ones; a split interval's halves interpolate the
    # coarse polynomial at the same number of points, so they are the same polynomial there too
    np.testing.assert_allclose(finer.states(on_finer, times), tr.states(sol, times), atol=1e-9)


def test_refining_the_failed_intervals_gives_an_optimum_the_replay_confirms(rejected: tuple) -> None:
    tr, x0, sol, rep, margins = rejected
    r = refine(tr, x0, sol, rep, margins=margins)
    assert r.replay.passed and 1 <= r.rounds <= tr.cfg.collocation.refine_rounds
    assert r.transcription.n > tr.n and r.solution.t.size == r.transcription.n + 1
    assert r.replay.max_defect_deg <= tr.cfg.replay.defect_deg
    # the same problem: its margins still hold on the refined optimum (the knee at most 1 deg below the threshold)
    assert r.replay.max_knee_deg <= tr.cfg.thresholds.hyperextension_deg - 1.0 + 1e-3
    # stored on the map's own mesh: the refined optimum's values at the old boundaries
    x, u = on_mesh(r.solution, tr.t)
    assert x.shape == (tr.n + 1, 6) and u.shape == (tr.n + 1, 2)
    np.testing.assert_array_equal(x[-1], r.solution.x[-1])


def test_no_refinement_rounds_keep_the_rejected_optimum(rejected: tuple) -> None:
    from dataclasses import replace

    tr, x0, sol, rep, margins = rejected
    none = Transcription(tr.model, replace(tr.cfg, collocation=replace(tr.cfg.collocation, refine_rounds=0)))
    r = refine(none, x0, sol, rep, margins=margins)
    assert r.rounds == 0 and r.solution is sol and not r.replay.passed
