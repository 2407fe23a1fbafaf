"""The wrong policies that corruptions roll out, in the stable-baselines3 ``predict`` convention."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from harness.learner import Policy


def _batch_size(observation: np.ndarray) -> int:
    # A vectorized env gives (n_envs, *obs_shape); Discrete observations are (n_envs,).
    observation = np.asarray(observation)
    return 1 if observation.ndim == 0 else len(observation)


class UniformPolicy:
    """Uniformly random actions of a discrete action space, from a seeded generator.

    Args:
        n_actions: Size of the action space.
        seed: Seed of the action sampling.

    """

    def __init__(self, n_actions: int, seed: int) -> None:
        self.n_actions = n_actions
        self._rng = np.random.default_rng(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        """Return one uniformly random action per observation, whatever ``deterministic`` says."""
        actions = self._rng.integers(self.n_actions, size=_batch_size(observation))
        return actions, state


class PermutedPolicy:
    """Another policy with its actions mapped through a permutation: ``a -> permutation[a]``.

    Args:
        policy: The policy whose actions are permuted (the expert, for the adversary).
        permutation: ``permutation[a]`` is the action played when ``policy`` plays ``a``.
        greedy: Always ask ``policy`` for its greedy action, whatever the caller asks.

    """

    def __init__(self, policy: Policy, permutation: Sequence[int], greedy: bool = False) -> None:
        self.policy = policy
        self.permutation = np.asarray(permutation, dtype=np.int64)
        self.greedy = greedy

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        """Return the permuted actions of the wrapped policy."""
        actions, state = self.policy.predict(
            observation,
            state=state,
            episode_start=episode_start,
            deterministic=deterministic or self.greedy,
        )
        return self.permutation[np.asarray(actions, dtype=np.int64)], state
