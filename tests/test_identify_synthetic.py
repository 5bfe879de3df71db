"""The dataset generator: the dataset layout, and the shipped datasets regenerate bit for bit."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from orthosis_cli.identify import synthetic
from orthosis_cli.identify.data import read_shank
from orthosis_cli.model import Model

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "datasets"


def _arrays(path: Path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as fh:
        fh.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
    return out


def test_shipped_ankle_and_shank_datasets_regenerate_bit_for_bit(model: Model, tmp_path: Path) -> None:
    paths = synthetic.write_datasets(
        model, synthetic.SyntheticConfig(), tmp_path, model_path=ROOT / "configs/paper/model.yaml",
        experiments=("ankle", "shank"),
    )  # fmt: skip
    for key, name in (("ankle", "ankle_load.h5"), ("shank", "shank_release.h5")):
        new, old = _arrays(paths[key]), _arrays(DATA / name)
        assert new.keys() == old.keys()
        for k in old:
            assert np.array_equal(new[k], old[k]), (name, k)


@pytest.mark.parametrize(
    ("name", "experiment"),
    [("ankle_load.h5", "ankle-load"), ("shank_release.h5", "shank-release"),
     ("thigh_torso_excitation.h5", "thigh-torso-excitation")],
)  # fmt: skip
def test_shipped_datasets_follow_the_layout(name: str, experiment: str) -> None:
    path = DATA / name
    assert path.stat().st_size < 3_000_000
    with h5py.File(path, "r") as fh:
        assert fh.attrs["kind"] == "orthosis/dataset"
        assert fh.attrs["experiment"] == experiment
        assert fh.attrs["seed"] == synthetic.SyntheticConfig().seed
        assert yaml.safe_load(fh.attrs["truth_yaml"])  # ground truth, for tests and reports only
        assert json.loads(fh.attrs["inputs"])[0]["path"].endswith("model.yaml")
        if experiment == "ankle-load":
            assert set(np.unique(fh["direction"][()])) == {-1, 1}
        if experiment == "thigh-torso-excitation":
            assert fh["q_rad"].shape == fh["u_nm"].shape == (24000, 2)
            assert fh.attrs["sample_rate_hz"] == 200.0
            # the thigh hangs about -pi/2 in the upside-down fixture
            assert abs(np.mean(fh["q_rad"][:, 0]) + np.pi / 2) < 0.2


def test_release_trials_start_at_the_cable_angle_and_decay(model: Model) -> None:
    data = read_shank(DATA / "shank_release.h5")
    assert {tr.direction for tr in data.trials} == {-1, 1}
    for tr in data.trials:
        before = tr.angle[tr.t < tr.release_time]
        late = tr.angle[tr.t > tr.t[-1] - 0.3]
        assert np.ptp(before) < 1e-3  # held still by the cable
        assert np.ptp(late) < 0.1 * abs(before.mean() - model.ankle.theta_star)
        assert abs(late.mean() - model.ankle.theta_star) < 1e-3  # settles at the zero-moment angle


def test_excitation_matches_the_paper() -> None:
    exp = synthetic.ThighTorsoExperiment()
    t = np.arange(0.0, 30.0, 1e-3)
    u = synthetic.excitation(exp, t)
    assert np.max(np.abs(u[:, 0])) == pytest.approx(6.0, rel=1e-4)
    assert np.max(np.abs(u[:, 1])) == pytest.approx(2.5, rel=1e-4)
    # 11 and 10 cycles per 30 s: count upward zero crossings
    for j, cycles in ((0, 11), (1, 10)):
        s = np.sign(u[1:, j]) > np.sign(u[:-1, j])
        assert int(s.sum()) in (cycles - 1, cycles)
    # they start out of phase and are in phase half-way through the period
    assert u[100, 0] * u[100, 1] < 0
    k = int(15.0 / 1e-3)
    assert np.sign(np.diff(u[k - 1 : k + 1, 0])) == np.sign(np.diff(u[k - 1 : k + 1, 1]))
