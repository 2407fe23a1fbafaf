"""The log-linear (max-ent) policy RM-ENT learns."""

from __future__ import annotations

import numpy as np

from harness.features import FeatureMap
from harness.learner import sample_actions
from rment_plugin.likelihood import log_policy, log_softmax

#: Logits this close to the largest count as tied; the lowest action index wins.
TIE_TOLERANCE = 1e-6


class LogLinearPolicy:
    """``pi(a|s) ∝ exp(phi(s) · Λ[:, a])`` over discrete actions.

    Follows stable-baselines3's ``predict`` convention, so
    ``evaluate_policy`` runs it directly.

    Args:
        features: The fitted state feature map ``phi``.
        params: ``Λ``, shape ``(n_features, n_actions)``.
        seed: Seed of the generator that samples actions when not greedy.

    """

    def __init__(self, features: FeatureMap, params: np.ndarray, seed: int) -> None:
        self.features = features
        self.params = np.asarray(params, dtype=np.float64)
        self._rng = np.random.default_rng(seed)

    @property
    def n_actions(self) -> int:
        """Number of discrete actions."""
        return self.params.shape[1]

    def action_probabilities(self, observation: np.ndarray) -> np.ndarray:
        """Return ``pi(·|s)`` for a batch of observations, shape ``(n, n_actions)``."""
        return np.exp(log_policy(self.features.transform(observation), self.params))

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Return one action per observation: greedy, or sampled from ``pi``.

        Greedy actions break ties (states the demonstrations never constrain
        have equal logits) by the lowest action index, so the result does not
        depend on round-off in the fitted parameters.

        Args:
            observation: A batch of observations ``(n, *obs_shape)``.
            state: Unused (the policy is not recurrent); returned unchanged.
            episode_start: Unused.
            deterministic: Greedy when true, sampled otherwise.

        """
        logits = self.features.transform(observation) @ self.params
        if deterministic:
            tied = logits >= logits.max(axis=1, keepdims=True) - TIE_TOLERANCE
            return tied.argmax(axis=1), state
        return sample_actions(np.exp(log_softmax(logits)), self._rng), state
