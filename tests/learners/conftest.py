from __future__ import annotations

import numpy as np
import pytest

from harness import plugins
from harness.demos import rollouts


class BalancingController:
    """Pushes the cart toward the side the pole leans to: holds CartPole for 500 steps."""

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        obs = np.asarray(observation).reshape(-1, 4)
        return (obs[:, 2] + 0.5 * obs[:, 3] > 0).astype(np.int64), state


@pytest.fixture(scope="session")
def grid_demos():
    """Ten greedy grid-world expert demonstrations (8 steps each, always 'up' first)."""
    spec = plugins.get_env("gridworld")
    return rollouts(spec, spec.load_expert(0), 10, seed=0, deterministic=True)


@pytest.fixture(scope="session")
def cartpole_demos():
    """Two demonstrations of the balancing controller, 500 steps each."""
    return rollouts(plugins.get_env("cartpole"), BalancingController(), 2, seed=0)
