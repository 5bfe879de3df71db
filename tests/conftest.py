"""Shared fixtures: the paper's shipped configs and a model built from them."""

from __future__ import annotations

from pathlib import Path

import pytest

from orthosis_cli.api import load_model
from orthosis_cli.model import Model

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"


@pytest.fixture(scope="session")
def paper_dir() -> Path:
    return PAPER


@pytest.fixture(scope="session")
def model() -> Model:
    return load_model(PAPER / "model.yaml")
