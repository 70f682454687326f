"""Shared test fixtures: the recorded real data in ../shared/fixtures and small configs."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _fixtures_root() -> Path:
    env = os.environ.get("HAB_FIXTURES")
    return Path(env) if env else REPO.parent / "shared" / "fixtures"


@pytest.fixture(scope="session")
def fixtures_dir() -> Path:
    """The folder of recorded real responses (skips the test, with the reason, when absent)."""
    root = _fixtures_root()
    if not root.is_dir():
        pytest.skip(f"recorded fixtures not found at {root} (set HAB_FIXTURES to their folder)")
    return root


@pytest.fixture(scope="session")
def cfg():
    """The repository's default config, validated."""
    from hab.config import load_config

    return load_config()
