"""Shared fixtures: paths of the example specs and a builder of spec variants."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs"


@pytest.fixture
def example1_path() -> Path:
    return SPECS / "example1.yaml"


@pytest.fixture
def example1_text(example1_path) -> str:
    return example1_path.read_text()


@pytest.fixture
def example1_data(example1_text) -> dict:
    return yaml.safe_load(example1_text)
