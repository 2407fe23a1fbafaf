"""The wrong policies that corruptions roll out, in the stable-baselines3 ``predict`` convention."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from harness.policy import BoxPolicy, Policy


class UniformPolicy(Policy):
    """Uniformly random actions of a discrete action space, from a seeded generator.

    Args:
        n_actions: Size of the action space.
        seed: Seed of the action sampling.

    """

    def __init__(self, n_actions: int, seed: int) -> None:
        super().__init__(seed=seed)
        self.n_actions = n_actions

    def sample(self, observations: np.ndarray) -> np.ndarray:
        """Return one uniformly random action per observation."""
        return self.rng.integers(self.n_actions, size=len(observations))

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        """Return random actions too: a random policy has no greedy action."""
        return self.sample(observations)


class PermutedPolicy(Policy):
    """Another policy with its actions mapped through a permutation: ``a -> permutation[a]``.

    Args:
        policy: The policy whose actions are permuted (the expert, for the adversary).
        permutation: ``permutation[a]`` is the action played when ``policy`` plays ``a``.
        greedy: Always ask ``policy`` for its greedy action, whatever the caller asks.

    """

    def __init__(self, policy: Policy, permutation: Sequence[int], greedy: bool = False) -> None:
        super().__init__()
        self.policy = policy
        self.permutation = np.asarray(permutation, dtype=np.int64)
        self.always_greedy = greedy

    def _permuted(self, observations: np.ndarray, deterministic: bool) -> np.ndarray:
        actions, _ = self.policy.predict(observations, deterministic=deterministic)
        return self.permutation[np.asarray(actions, dtype=np.int64)]

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        """Return the permuted greedy actions of the wrapped policy."""
        return self._permuted(observations, True)

    def sample(self, observations: np.ndarray) -> np.ndarray:
        """Return the permuted sampled (or, if ``greedy``, greedy) actions of the wrapped policy."""
        return self._permuted(observations, self.always_greedy)


class UniformBoxPolicy(BoxPolicy):
    """Actions drawn uniformly from a bounded ``Box``, from a seeded generator.

    Args:
        low: Lower bounds of the box.
        high: Upper bounds of the box.
        seed: Seed of the action sampling.

    """

    def __init__(self, low: np.ndarray, high: np.ndarray, seed: int) -> None:
        super().__init__(low, high, seed=seed)

    def draw_action(self, observations: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return one uniform action per observation."""
        return rng.uniform(self.low, self.high, size=(len(observations), *self.low.shape))

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        """Return random actions too: a random policy has no greedy action."""
        return self.sample(observations)


class MirroredPolicy(BoxPolicy):
    """Another policy with its ``Box`` actions mirrored within the bounds: ``a -> low + high - a``.

    Args:
        policy: The policy whose actions are mirrored (the expert, for the adversary).
        low: Lower bounds of the box.
        high: Upper bounds of the box.
        greedy: Always ask ``policy`` for its greedy action, whatever the caller asks.

    """

    def __init__(
        self, policy: Policy, low: np.ndarray, high: np.ndarray, greedy: bool = False
    ) -> None:
        super().__init__(low, high)
        self.policy = policy
        self.always_greedy = greedy

    def _mirrored(self, observations: np.ndarray, deterministic: bool) -> np.ndarray:
        actions, _ = self.policy.predict(observations, deterministic=deterministic)
        return self.low + self.high - np.asarray(actions, dtype=np.float64)

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        """Return the mirrored greedy actions of the wrapped policy."""
        return self.clip(self._mirrored(observations, True))

    def sample(self, observations: np.ndarray) -> np.ndarray:
        """Return the mirrored sampled (or, if ``greedy``, greedy) actions of the wrapped policy.

        The randomness is the wrapped policy's own.
        """
        return self.clip(self._mirrored(observations, self.always_greedy))
