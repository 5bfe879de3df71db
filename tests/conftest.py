"""Shared fixtures: the paper's shipped configs and a model built from them."""

from __future__ import annotations

from orthosis_cli.parallel import single_threaded_blas

# as the CLI does: one BLAS thread (parallelism comes from processes); before numpy loads
single_threaded_blas()

import os  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

from orthosis_cli.api import load_model  # noqa: E402
from orthosis_cli.model import Model  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"
# the MPC's compiled linearisation is cached here, inside the checkout, not in the user's ~/.cache
os.environ.setdefault("ORTHOSIS_CACHE_DIR", str(ROOT / ".cache" / "orthosis-cli"))


@pytest.fixture(scope="session")
def paper_dir() -> Path:
    return PAPER


@pytest.fixture(scope="session")
def model() -> Model:
    return load_model(PAPER / "model.yaml")
