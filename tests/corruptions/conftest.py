from __future__ import annotations

import pytest

from harness import plugins
from harness.demos import generate


@pytest.fixture(scope="session")
def grid():
    return plugins.get_env("gridworld")


@pytest.fixture(scope="session")
def clean(grid):
    return generate(grid, 4, seed=0)
