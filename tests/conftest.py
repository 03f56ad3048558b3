"""Shared test helpers."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


@pytest.fixture
def machine_config_path() -> Path:
    return CONFIGS / "machine_tending.yaml"


@pytest.fixture
def machine_examples_path() -> Path:
    return CONFIGS / "machine_tending.examples.yaml"
