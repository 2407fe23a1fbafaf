"""``random``: rollouts of a uniformly random policy (the paper's "random demonstrations").

Each demonstration is a real episode of the environment in which every
action is drawn uniformly; its reset seed is recorded, so replaying its
actions from that seed reproduces its states. With Box actions the random policy draws uniformly
from the action box.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from harness.corruptions.kinds import RolloutCorruption
from harness.corruptions.policies import UniformBoxPolicy, UniformPolicy
from harness.envs.spec import EnvSpec
from harness.policy import Policy


class RandomRollouts(RolloutCorruption):
    """Rollouts of a uniformly random policy in the environment."""

    name: ClassVar[str] = "random"

    def policy(self, spec: EnvSpec, n_actions: int, *, seed: int) -> Policy:
        """Return the uniform policy over the ``n_actions`` actions."""
        return UniformPolicy(n_actions, seed)

    def box_policy(self, spec: EnvSpec, low: np.ndarray, high: np.ndarray, *, seed: int) -> Policy:
        """Return the uniform policy over the action box."""
        return UniformBoxPolicy(low, high, seed)
