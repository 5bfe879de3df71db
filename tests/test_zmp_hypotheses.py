"""The ZMP hypotheses of Sect. 4.2: each is a viability option that is off by default, and each acts."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from orthosis_cli.config import apply_overrides, from_mapping, load, to_mapping
from orthosis_cli.control.controllers import load_controller
from orthosis_cli.model import Model
from orthosis_cli.report import manifest
from orthosis_cli.sim.viability import ViabilityConfig, compute_cells

ROOT = Path(__file__).resolve().parent.parent


def test_the_makefile_and_the_report_take_the_hypotheses_from_the_results_manifest() -> None:
    text = (ROOT / "Makefile").read_text()
    # the Makefile keeps no list of its own: its manifest.mk asks the manifest for the names and each one's options
    assert 'echo "ZMP_HYP := $$($(MANIFEST) zmp)"' in text
    assert 'echo "ZMP_SETS_$$h := $$($(MANIFEST) zmp-sets $$h)"' in text
    assert "$(ZMP_SETS_$*)" in text and not re.search(r"^ZMP_(HYP|SETS_\w+) *:?=", text, re.M)
    hyps = manifest.load().hypotheses()
    assert list(hyps) == ["base", "a", "b", "c", "d", "e1", "e2", "ac", "bc"]
    assert manifest.main(["zmp-sets", "ac"]) == 0
    for name, h in hyps.items():
        cfg = from_mapping(ViabilityConfig, apply_overrides(to_mapping(ViabilityConfig()), list(h.sets), name))
        assert (cfg == ViabilityConfig()) == (name == "base"), name  # every option but base changes the map


def test_no_hypothesis_is_a_default(paper_dir: Path) -> None:
    cfg = load(ViabilityConfig, paper_dir / "viability.yaml")
    assert not cfg.judging.stop_at_first_failure
    assert cfg.judging.zmp_supported_mass_kg is None and cfg.judging.zmp_min_vertical_force_n is None
    assert not cfg.plant.knee_stop.enabled


@pytest.mark.parametrize(
    ("sets", "effect"),
    [
        # an unreachable threshold on the vertical reaction leaves no ZMP exit
        (["judging.zmp_min_vertical_force_n=1000"], "no_zmp"),
        # more carried mass: never more exits than the pendulum's own
        (["judging.zmp_supported_mass_kg=40"], "fewer_zmp"),
        # stopping at the first failure: a cell is never both failures unless they start at the same step
        (["judging.stop_at_first_failure=true"], "fewer_both"),
    ],
)
def test_each_judging_option_acts_on_the_map(model: Model, paper_dir: Path, sets: list[str], effect: str) -> None:
    base = ViabilityConfig(duration_s=2.0)
    K, H = np.meshgrid(np.linspace(-30, 0, 4), np.linspace(-20, 60, 5))
    ctl = load_controller(paper_dir / "lqr.yaml", model)
    ref = compute_cells(model, ctl, base, K.ravel(), H.ravel())["outcome"]
    cfg = from_mapping(ViabilityConfig, apply_overrides(to_mapping(base), sets, "test"))
    mass = cfg.judging.zmp_supported_mass_kg
    if mass is not None:  # as the viability job applies it: the model's carried mass
        from orthosis_cli.api import load_model

        model = load_model(paper_dir / "model.yaml", [f"assumptions.supported_mass_kg={mass}"])
        ctl = load_controller(paper_dir / "lqr.yaml", model)
    got = compute_cells(model, ctl, cfg, K.ravel(), H.ravel())["outcome"]
    zmp = lambda o: np.isin(o, (2, 3)).sum()  # noqa: E731
    assert zmp(ref) > 0
    if effect == "no_zmp":
        assert zmp(got) == 0
    elif effect == "fewer_zmp":
        assert zmp(got) < zmp(ref)
    else:
        assert (got == 3).sum() < max((ref == 3).sum(), 1)
