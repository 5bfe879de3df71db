"""A plan library: the plan of the nearest start, picked per run in every command, packed per cell in the engine."""

from __future__ import annotations

import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from orthosis_cli import artefacts
from orthosis_cli.cli.app import app
from orthosis_cli.control.controllers import load_controller
from orthosis_cli.control.library import LibraryLaw, PlanLibrary, read_library, write_library
from orthosis_cli.control.linearize import linear_plant
from orthosis_cli.control.lqr import lqr_gain, open_loop
from orthosis_cli.control.tracking import X_UPRIGHT, TrackingLaw
from orthosis_cli.errors import ArtefactError, ConfigError
from orthosis_cli.model import Model
from orthosis_cli.sim import viability as vb

sys.path.insert(0, str(Path(__file__).parent))
runner = CliRunner()

#: the plans' starts (ankle, knee, hip), deg from upright
STARTS = np.array([[4.0, -23.6, 54.0], [5.0, -10.0, 20.0], [6.0, -5.0, 0.0]])


def _tables(model: Model, start_deg: np.ndarray, n: int = 61, horizon: float = 1.5) -> dict[str, np.ndarray]:
    """A reference from ``start_deg`` to upright with gains that vary along it (not a solved plan)."""
    t = np.linspace(0.0, horizon, n)
    s = (t / horizon)[:, None]
    start = X_UPRIGHT[:3] + np.radians(start_deg)
    q = X_UPRIGHT[:3] + (start - X_UPRIGHT[:3]) * (1 - s) ** 2
    qd = -2.0 * (start - X_UPRIGHT[:3]) * (1 - s) / horizon
    A, B = open_loop(linear_plant(model))
    Ku = np.asarray(lqr_gain(A, B, np.eye(6), 0.1 * np.eye(2))[0])
    u_ref = np.stack([2.0 * np.sin(3 * t + start_deg[1]), -3.0 * np.cos(2 * t)], axis=1)
    K = Ku[None] * (1.0 + 0.3 * np.sin(5 * t + start_deg[2] / 10))[:, None, None]
    return {"t": t, "x_ref": np.concatenate([q, qd], axis=1), "u_ref": u_ref, "K": K, "K_upright": Ku}


def make_library(model: Model, digest: str | None = None) -> PlanLibrary:
    tabs = [_tables(model, s) for s in STARTS]
    return PlanLibrary(
        starts_deg=STARTS.copy(),
        t=tabs[0]["t"],
        x_ref=np.stack([t["x_ref"] for t in tabs]),
        u_ref=np.stack([t["u_ref"] for t in tabs]),
        K=np.stack([t["K"] for t in tabs]),
        K_upright=tabs[0]["K_upright"],
        torque_limit_nm=17.2,
        model_sha256=model.digest() if digest is None else digest,
        source="<test>",
        margin_level=np.array([1, 2, 1]),
    )


@pytest.fixture
def library(tmp_path: Path, model: Model) -> Path:
    path = tmp_path / "library.h5"
    write_library(path, artefacts.Provenance.for_inputs(artefacts.PLAN_LIBRARY_KIND, []), make_library(model))
    return path


def _controller(library: Path, pick: str) -> Path:
    path = library.parent / f"{pick}.yaml"
    path.write_text(f"type: library\nlibrary:\n  library: {library.name}\n  pick: {pick}\n")
    return path


def _x0(model: Model, knee: float, hip: float) -> np.ndarray:
    return vb.initial_states(model, np.array([knee]), np.array([hip]))[0]


def test_a_run_tracks_the_plan_of_the_nearest_start_in_knee_and_hip(library: Path, model: Model) -> None:
    law = load_controller(_controller(library, "nearest"), model)
    assert isinstance(law, LibraryLaw) and law.lib.n_plans == 3
    X0 = vb.initial_states(model, np.array([-22.0, -11.0, -4.0, -16.0]), np.array([50.0, 18.0, 3.0, 37.0]))
    np.testing.assert_array_equal(law.choose(X0), [0, 1, 2, 1])
    # the ankle plays no part: the same knee and hip with another ankle picks the same plan
    moved = X0.copy()
    moved[:, 0] += 0.1
    np.testing.assert_array_equal(law.choose(moved), law.choose(X0))
    assert float(law.distance_deg(X0[0])) == pytest.approx(math.hypot(1.6, 4.0))
    assert law.for_start(X0[1]) is law.laws[1]


def test_a_library_without_a_start_is_refused_with_a_clear_line(library: Path, model: Model) -> None:
    law = load_controller(library, model)
    with pytest.raises(ConfigError, match="picks its plan from a run's start"):
        law.torques(np.zeros(3), np.zeros(3))


def test_viability_runs_each_cell_on_the_plan_it_picked_in_the_compiled_engine(library: Path, model: Model) -> None:
    law = load_controller(_controller(library, "nearest"), model)
    cfg = vb.ViabilityConfig(duration_s=2.0)
    knee, hip = np.array([-22.0, -11.0, -4.0, -16.0, -8.0]), np.array([50.0, 18.0, 3.0, 37.0, 10.0])
    got = vb.compute_cells(model, law, cfg, knee, hip)
    X0 = vb.initial_states(model, knee, hip)
    for i, k in enumerate(law.choose(X0)):
        one = vb.compute_cells(model, law.laws[int(k)], cfg, knee[i : i + 1], hip[i : i + 1])
        for name, values in one.items():
            np.testing.assert_array_equal(got[name][i : i + 1], values, err_msg=f"cell {i}, {name}")


def test_simulate_tracks_the_picked_plan(library: Path, model: Model, paper_dir: Path, tmp_path: Path) -> None:
    from orthosis_cli.sim.simulate import InitialCondition, SimulateConfig, simulate

    law = load_controller(_controller(library, "nearest"), model)
    cfg = SimulateConfig(initial=InitialCondition(knee_deg=-11.0, hip_deg=18.0), duration_s=1.0)
    a = simulate(model, law, cfg)
    b = simulate(model, law.laws[1], cfg)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.u, b.u)
    res = runner.invoke(
        app,
        [
            *["simulate", "--model", str(paper_dir / "model.yaml"), "--controller", str(library)],
            *["--set", "duration_s=0.5", "--out", str(tmp_path / "sim.h5"), "--json"],
        ],
    )
    assert res.exit_code == 0, res.output


def test_robustness_packs_each_runs_plan(library: Path, model: Model, paper_dir: Path, tmp_path: Path) -> None:
    args = ["robustness", "--model", str(paper_dir / "model.yaml"), "--controller", str(library)]
    args += ["--set", "only=[lag]", "--set", "criteria.lag.levels=2", "--set", "duration_s=0.5"]
    res = runner.invoke(app, [*args, "--out", str(tmp_path / "rob.h5"), "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["criteria"]["lag"]["runs"] == 2


def test_the_rig_picks_the_plan_from_the_measured_start_before_it_enables(library: Path, model: Model) -> None:
    from rig_support import IDEAL, ideal_config

    from orthosis_cli.rig.run import RigRunSpec, run_rig

    law = load_controller(_controller(library, "nearest"), model)
    out = library.parent / "rig.h5"
    run_rig(model, law, RigRunSpec("crouch-to-stand"), ideal_config(0.4), IDEAL, out)
    with h5py.File(out) as fh:
        events = [json.loads(e) for e in fh["events"][()]]
        t, q, qd, u = (fh[f"host/{k}"][()] for k in ("t_s", "q", "qd", "u_cmd"))
    picked = [e for e in events if e.get("kind") == "plan"]
    assert len(picked) == 1 and "nearest start" in picked[0]["detail"], events[:5]
    first_enable = next(i for i, e in enumerate(events) if e.get("kind") == "command" and e.get("name") == "enable")
    assert events.index(picked[0]) < first_enable
    # the rig's crouch is Sect. 4.1's: plan 0; every enabled period tracks it from the first ENABLE
    plan = law.laws[0]
    on = np.abs(u).sum(axis=(1, 2)) > 0
    t0 = t[np.argmax(on)]
    expect = np.stack([plan.torques(q[k], qd[k], t=t[k] - t0) for k in np.nonzero(on)[0]])
    np.testing.assert_allclose(u[on], expect, rtol=1e-12, atol=1e-12)


def test_a_library_for_another_model_is_refused_naming_it(model: Model, tmp_path: Path) -> None:
    path = tmp_path / "other.h5"
    prov = artefacts.Provenance.for_inputs(artefacts.PLAN_LIBRARY_KIND, [])
    write_library(path, prov, make_library(model, digest="0" * 64))
    with pytest.raises(ConfigError, match=r"other\.h5: a plan library for another model"):
        load_controller(path, model)


def test_a_library_whose_tables_do_not_fit_is_damage(model: Model, tmp_path: Path) -> None:
    lib = make_library(model)
    bad = replace(lib, K=lib.K[:, :-1])
    path = tmp_path / "bad.h5"
    write_library(path, artefacts.Provenance.for_inputs(artefacts.PLAN_LIBRARY_KIND, []), bad)
    with pytest.raises(ArtefactError, match=r"bad.h5: /K: expected shape"):
        read_library(path)


def test_analyze_of_a_library_is_the_upright_lqr_its_plans_end_in(library: Path, model: Model) -> None:
    law = load_controller(library, model)
    P, D = law.jacobians()
    np.testing.assert_array_equal(P, -law.lib.K_upright[:, :3])
    np.testing.assert_array_equal(D, -law.lib.K_upright[:, 3:])
    assert isinstance(law.laws[0], TrackingLaw)


def test_a_blend_weights_the_plans_at_the_corners_of_the_triangle_that_holds_the_start(
    library: Path, model: Model
) -> None:
    law = load_controller(_controller(library, "blend"), model)
    assert isinstance(law, LibraryLaw)
    X0 = vb.initial_states(model, np.array([-12.0, -10.0]), np.array([22.0, 20.0]))
    idx, w = law.weights(X0)
    # inside the one triangle: every plan takes part, and the weights give the start's knee and hip back
    assert sorted(idx[0]) == [0, 1, 2] and np.all(w[0] > 0) and w[0].sum() == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(w[0] @ STARTS[idx[0], 1:3], [-12.0, 22.0], atol=1e-12)
    # on a plan's own start the blend is that plan alone, and its law is the plan's
    assert w[1].max() == pytest.approx(1.0, abs=1e-12)
    # the blend's tables are the weighted sum of its plans' at every time (the tables are linear in t)
    times = np.array([0.0, 0.37, 0.7, 1.5])
    got = law.for_start(X0[0]).reference(times)
    parts = [law.laws[int(k)].reference(times) for k in idx[0]]
    for j, name in enumerate(("x_ref", "u_ref", "K")):
        want = sum(wk * part[j] for wk, part in zip(w[0], parts, strict=True))
        np.testing.assert_allclose(got[j], want, rtol=1e-12, atol=1e-12, err_msg=name)


def test_a_blend_outside_the_triangles_tracks_the_nearest_plan(library: Path, model: Model) -> None:
    law = load_controller(_controller(library, "blend"), model)
    X0 = vb.initial_states(model, np.array([-28.0]), np.array([58.0]))
    idx, w = law.weights(X0)
    assert idx[0][0] == 0 and list(w[0]) == [1.0, 0.0, 0.0]
    assert law.for_start(X0[0]) is law.laws[0]
    assert "nearest start" in law.describe(X0[0]) and "outside" in law.describe(X0[0])


def test_viability_of_a_blend_runs_each_cell_on_its_own_blend_in_the_compiled_engine(
    library: Path, model: Model
) -> None:
    law = load_controller(_controller(library, "blend"), model)
    cfg = vb.ViabilityConfig(duration_s=1.0)
    knee, hip = np.array([-12.0, -9.0, -28.0, -10.0]), np.array([22.0, 15.0, 58.0, 20.0])
    got = vb.compute_cells(model, law, cfg, knee, hip)
    X0 = vb.initial_states(model, knee, hip)
    for i in range(knee.size):
        one = vb.compute_cells(model, law.for_start(X0[i]), cfg, knee[i : i + 1], hip[i : i + 1])
        for name, values in one.items():
            np.testing.assert_array_equal(got[name][i : i + 1], values, err_msg=f"cell {i}, {name}")


def test_a_pick_that_is_neither_nearest_nor_blend_is_refused_naming_the_key(library: Path, model: Model) -> None:
    path = library.parent / "bad.yaml"
    path.write_text(f"type: library\nlibrary:\n  library: {library.name}\n  pick: closest\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml.*library\.pick.*nearest, blend"):
        load_controller(path, model)


def test_a_library_artefact_given_as_the_controller_blends(library: Path, model: Model) -> None:
    law = load_controller(library, model)
    assert isinstance(law, LibraryLaw) and law.pick == "blend"
    # on a plan's own start the blend is that plan, the very law, whatever the triangle's corner order
    X0 = vb.initial_states(model, STARTS[:, 1], STARTS[:, 2])
    for i in range(3):
        assert law.for_start(X0[i]) is law.laws[i]


def model_of(paper_dir: Path) -> Model:
    from orthosis_cli.model.io import load_model

    return load_model(paper_dir / "model.yaml")


def _rig_planning(library: Path, limit_s: float) -> Path:
    path = library.parent / "plan_on_rig.yaml"
    path.write_text(
        f"type: library\nlibrary:\n  library: {library.name}\n  plan_on_rig:\n    beyond_deg: 0.0\n"
        f"    config: paper:plan\n    time_limit_s: {limit_s}\n"
    )
    return path


def _run_rig(paper_dir: Path, controller: Path, out: Path) -> object:
    args = ["run-rig", "--model", str(paper_dir / "model.yaml"), "--controller", str(controller)]
    args += ["-e", "crouch-to-stand", "--out", str(out), "--json"]
    args += ["--set", "experiments.crouch_to_stand.duration_s=0.4", "--set", "truth.ideal=true"]
    return runner.invoke(app, args)


def test_a_rig_start_that_cannot_be_planned_in_time_leaves_the_device_disabled_exit_6(
    library: Path, paper_dir: Path, tmp_path: Path
) -> None:
    out = tmp_path / "rig.h5"
    # 0.05 s is less than the planning process takes to start: the limit passes, the child is stopped
    res = _run_rig(paper_dir, _rig_planning(library, 0.05), out)
    assert res.exit_code == 6, res.output
    lines = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "within 0.05 s" in lines[0] and "not enabled" in lines[0], res.output
    # nothing recorded, nothing left: the retry is not refused as "output exists"
    assert not out.exists()


def test_the_rig_plans_a_start_no_plan_is_near_before_it_enables_and_tracks_that_plan(
    library: Path, paper_dir: Path, tmp_path: Path
) -> None:
    out = tmp_path / "rig.h5"
    res = _run_rig(paper_dir, _rig_planning(library, 600.0), out)
    assert res.exit_code == 0, res.output
    with h5py.File(out) as fh:
        events = [json.loads(e) for e in fh["events"][()]]
        t, q, qd, u = (fh[f"host/{k}"][()] for k in ("t_s", "q", "qd", "u_cmd"))
    names = [e.get("name") for e in events if e.get("kind") == "plan"]
    assert names == ["planning", "planned"], events[:6]
    planned = next(e for e in events if e.get("name") == "planned")
    assert "margin level" in planned["detail"]
    first_enable = next(i for i, e in enumerate(events) if e.get("kind") == "command" and e.get("name") == "enable")
    assert events.index(planned) < first_enable
    # what it tracked is the new plan, not a pick of the library's: their commands differ from the first period
    law = load_controller(library, model_of(paper_dir))
    on = np.nonzero(np.abs(u).sum(axis=(1, 2)) > 0)[0]
    t0 = t[on[0]]
    picked = law.for_start(np.concatenate([q[on[0]].mean(axis=0), np.zeros(3)]))
    lib_u = np.stack([picked.torques(q[k], qd[k], t=t[k] - t0) for k in on])
    assert np.abs(u[on] - lib_u).max() > 0.5
