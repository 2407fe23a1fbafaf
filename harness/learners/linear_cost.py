"""Linear costs over state-action features, as in Ho, Gupta and Ermon (ICML 2016).

For an observation ``s`` standardized with the expert data's statistics,
``z = (s - mean) / std``, and a discrete action ``a``, the feature vector
``phi(s, a)`` has one block ``[z, (0.01 z)^2]`` per action, filled only in the
slot of ``a``, and one constant 1: ``|A| * 2 * dim(z) + 1`` entries.

For a ``Box`` action ``a`` of dimension ``d``, scaled to ``u`` in ``[-1, 1]``
by the bounds (:class:`BoxLinearCostFeatures`), the same state block ``b(s)``
is crossed with ``[1, u_1, u_1^2, ..., u_d, u_d^2]``: ``2 * dim(z) * (1 + 2d)
+ 1`` entries. A linear reward over them is, in every state, a quadratic in
each action coordinate, ``c(s) + sum_k (p_k(s) u_k + q_k(s) u_k^2)``, whose
peak ``-p_k(s) / (2 q_k(s))`` moves with the state: the reward can point at
the expert's action wherever it lies in the box, as the per-action blocks do
for discrete actions. Without the squares a linear reward peaks on the
bounds, and would push the policy to bang-bang control.

A reward is ``r(s, a) = v . phi(s, a)`` for a weight vector ``v`` that the
adversary's reward class chooses (:mod:`harness.learners.reward_classes`).
Tasks that end early on success shift rewards down by their running maximum
so that every reward is <= 0 (finishing sooner pays); tasks that end on
failure shift them up by their running minimum so that every reward is >= 0
(surviving pays).
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from harness.learners.policies import Standardization
from harness.learners.transitions import encode_observations
from harness.task import EpisodeEnd

#: Scale of the squared block, as in the original code (keeps it small next to z).
SQUARE_SCALE = 0.01


@dataclass(frozen=True)
class LinearCostFeatures:
    """The features ``phi(s, a)`` of Ho et al. (2016) for discrete actions.

    Attributes:
        observation_space: Observation space of the raw observations.
        standardization: Expert-data statistics of the encoded observations.
        n_actions: Number of discrete actions.

    """

    observation_space: gym.Space
    standardization: Standardization
    n_actions: int

    @property
    def block_dim(self) -> int:
        """Entries of one action's block: ``2 * dim(z)``."""
        return 2 * len(self.standardization.mean)

    @property
    def dim(self) -> int:
        """Number of features: ``|A|`` blocks of ``2 * len(z)`` entries, plus the constant."""
        return self.n_actions * self.block_dim + 1

    def __call__(self, observations: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Return ``phi`` of a batch of raw observations and actions, shape ``(N, dim)``."""
        z = self.standardization(encode_observations(observations, self.observation_space))
        block = np.concatenate([z, (SQUARE_SCALE * z) ** 2], axis=1)
        acts = np.asarray(actions).reshape(-1).astype(np.int64)
        n = len(z)
        phi = np.zeros((n, self.n_actions, self.block_dim))
        phi[np.arange(n), acts] = block
        return np.concatenate([phi.reshape(n, -1), np.ones((n, 1))], axis=1)

    def expectation(self, observations: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Return the plain (undiscounted) mean of ``phi`` over the pairs, shape ``(dim,)``."""
        return self(observations, actions).mean(axis=0)


class RunningShift:
    """Shifts rewards by their running maximum or minimum, by how the task ends.

    Ho et al. label a whole sampled batch at once, so their bound already
    covers that batch; here rewards are labelled step by step as the
    vectorized environments produce them, so the bound may still grow during
    a batch. Either way every shifted reward has the required sign.

    Args:
        episode_end: ``"success"`` keeps every reward <= 0 (subtract the
            running maximum), ``"failure"`` keeps every reward >= 0 (subtract
            the running minimum), ``"horizon"`` leaves rewards unchanged.

    """

    def __init__(self, episode_end: EpisodeEnd) -> None:
        if episode_end not in ("success", "failure", "horizon"):
            raise ValueError(
                f"episode_end must be 'success', 'failure' or 'horizon', got {episode_end!r}."
            )
        self.episode_end = episode_end
        #: The running bound subtracted so far (0 until the first rewards arrive).
        self.bound = 0.0
        self._seen = False

    def __call__(self, rewards: np.ndarray) -> np.ndarray:
        """Update the bound with ``rewards`` and return them shifted by it."""
        if self.episode_end == "horizon" or len(rewards) == 0:
            return rewards
        extreme = float(rewards.max() if self.episode_end == "success" else rewards.min())
        if not self._seen:
            self.bound, self._seen = extreme, True
        elif self.episode_end == "success":
            self.bound = max(self.bound, extreme)
        else:
            self.bound = min(self.bound, extreme)
        return rewards - self.bound


class LinearReward:
    """A reward function ``v . phi(s, a)``, shifted, for imitation's ``RewardVecEnvWrapper``.

    The weights are replaced between policy iterations (:attr:`weights`); the
    shift's running bound persists across them, as in the original code.

    Args:
        features: The feature map ``phi``.
        weights: Initial weights ``v``, shape ``(features.dim,)``.
        shift: The reward shift of the task.

    """

    def __init__(
        self,
        features: LinearCostFeatures | BoxLinearCostFeatures,
        weights: np.ndarray,
        shift: RunningShift,
    ):
        self.features = features
        self.weights = np.asarray(weights, dtype=np.float64)
        self.shift = shift

    def unshifted(self, observations: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Return ``v . phi(s, a)`` of a batch, shape ``(N,)``."""
        return self.features(observations, actions) @ self.weights

    def __call__(
        self,
        observations: np.ndarray,
        actions: np.ndarray,
        next_observations: np.ndarray,
        dones: np.ndarray,
    ) -> np.ndarray:
        """Return the shifted rewards of one vectorized step (imitation's ``RewardFn``)."""
        return self.shift(self.unshifted(observations, actions))


@dataclass(frozen=True)
class BoxLinearCostFeatures:
    """The features ``phi(s, a)`` for a flat ``Box`` action (see the module docstring).

    Attributes:
        observation_space: Observation space of the raw observations.
        standardization: Expert-data statistics of the encoded observations.
        action_space: The bounded ``Box`` of the actions.

    """

    observation_space: gym.Space
    standardization: Standardization
    action_space: gym.spaces.Box

    @property
    def block_dim(self) -> int:
        """Entries of the state block: ``2 * dim(z)``."""
        return 2 * len(self.standardization.mean)

    @property
    def dim(self) -> int:
        """Number of features: the state block times ``1 + 2d``, plus the constant."""
        return self.block_dim * (1 + 2 * self.action_space.shape[0]) + 1

    def __call__(self, observations: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Return ``phi`` of a batch of raw observations and actions, shape ``(N, dim)``."""
        z = self.standardization(encode_observations(observations, self.observation_space))
        block = np.concatenate([z, (SQUARE_SCALE * z) ** 2], axis=1)
        low, high = self.action_space.low, self.action_space.high
        acts = np.asarray(actions, dtype=np.float64).reshape(len(z), -1)
        # The environment plays the clipped action; an on-policy buffer holds the raw sample.
        u = (2.0 * np.clip(acts, low, high) - low - high) / (high - low)
        action_terms = np.concatenate(
            [np.ones((len(z), 1)), np.stack([u, u**2], axis=2).reshape(len(z), -1)], axis=1
        )
        phi = (block[:, :, None] * action_terms[:, None, :]).reshape(len(z), -1)
        return np.concatenate([phi, np.ones((len(z), 1))], axis=1)

    def expectation(self, observations: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Return the plain (undiscounted) mean of ``phi`` over the pairs, shape ``(dim,)``."""
        return self(observations, actions).mean(axis=0)


def cost_features(
    observation_space: gym.Space, standardization: Standardization, action_space: gym.Space
) -> LinearCostFeatures | BoxLinearCostFeatures:
    """Return the feature map ``phi(s, a)`` of the action space (discrete blocks or Box terms)."""
    if isinstance(action_space, gym.spaces.Box):
        return BoxLinearCostFeatures(observation_space, standardization, action_space)
    return LinearCostFeatures(observation_space, standardization, int(action_space.n))
