"""Shared test fixtures: the recorded real data in tests/fixtures/ and small configs."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FIXTURES = REPO / "tests" / "fixtures"


@pytest.fixture(scope="session")
def fixtures_dir() -> Path:
    """The folder of recorded real responses, carried by the repository (tests/fixtures/).

    Never skips: a clone without them is broken, so the test errors with the reason.
    """
    if not FIXTURES.is_dir():
        raise FileNotFoundError(f"recorded fixtures missing: {FIXTURES} is part of the repository")
    return FIXTURES


@pytest.fixture(scope="session")
def cfg():
    """The repository's default config, validated."""
    from hab.config import load_config

    return load_config()
