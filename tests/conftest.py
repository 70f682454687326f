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
    """The tests' config: the packaged default (validated) with the learned controller deciding
    every simulator step (`sim.control_interval_steps: 1`), the unit the tests count in."""
    from hab.core.config import load_config

    return load_config().with_("sim.control_interval_steps", 1)
