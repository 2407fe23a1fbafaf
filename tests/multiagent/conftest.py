from __future__ import annotations

import pytest

from harness import plugins


@pytest.fixture(scope="session")
def spread():
    """The registered simple-spread spec."""
    return plugins.get_env("simple-spread")


@pytest.fixture(scope="session")
def clean(spread):
    """Four joint expert demonstrations (twelve per-agent trajectories)."""
    return spread.generate(4, seed=0)
