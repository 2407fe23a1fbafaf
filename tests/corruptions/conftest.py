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


@pytest.fixture(scope="session")
def mountaincar():
    """MountainCar (three actions, a trained expert) and two clean demonstrations."""
    spec = plugins.get_env("mountaincar")
    return spec, generate(spec, 2, seed=0)
