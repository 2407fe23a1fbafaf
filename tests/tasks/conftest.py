from __future__ import annotations

import pytest

from harness import plugins
from harness.demos import generate


@pytest.fixture(scope="session")
def mountaincar():
    return plugins.get_env("mountaincar")


@pytest.fixture(scope="session")
def mc_demos(mountaincar):
    return generate(mountaincar, 3, seed=0)
