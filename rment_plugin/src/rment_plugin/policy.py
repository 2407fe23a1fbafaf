"""The policies RM-ENT learns: log-linear over discrete actions, linear-Gaussian over a Box."""

from __future__ import annotations

import numpy as np

from harness.features import FeatureMap
from harness.policy import BoxPolicy, Policy
from rment_plugin.gaussian import GaussianModel, GaussianParams
from rment_plugin.likelihood import log_policy

#: Logits this close to the largest count as tied; the lowest action index wins.
TIE_TOLERANCE = 1e-6


class LogLinearPolicy(Policy):
    """``pi(a|s) ∝ exp(phi(s) · Λ[:, a])`` over discrete actions.

    ``predict`` comes from :class:`harness.policy.Policy`, so
    ``evaluate_policy`` runs it directly.

    Args:
        features: The fitted state feature map ``phi``.
        params: ``Λ``, shape ``(n_features, n_actions)``.
        seed: Seed of the generator that samples actions when not greedy.

    """

    def __init__(self, features: FeatureMap, params: np.ndarray, seed: int) -> None:
        super().__init__(seed=seed)
        self.features = features
        self.params = np.asarray(params, dtype=np.float64)

    @property
    def n_actions(self) -> int:
        """Number of discrete actions."""
        return self.params.shape[1]

    def action_probabilities(self, observations: np.ndarray) -> np.ndarray:
        """Return ``pi(·|s)`` for a batch of observations, shape ``(n, n_actions)``."""
        return np.exp(log_policy(self.features.transform(observations), self.params))

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        """Return the most probable actions, ties broken by the lowest action index.

        States the demonstrations never constrain have equal logits; comparing
        logits within :data:`TIE_TOLERANCE` keeps the result independent of
        round-off in the fitted parameters.
        """
        logits = self.features.transform(observations) @ self.params
        tied = logits >= logits.max(axis=1, keepdims=True) - TIE_TOLERANCE
        return tied.argmax(axis=1)


class GaussianPolicy(BoxPolicy):
    """``pi(y|s) = N(y; Wᵀ phi(s), Σ)`` over a bounded ``Box`` (:mod:`rment_plugin.gaussian`).

    ``y`` is the model's action space; the model maps it to actions (clipped
    or squashed into the box, its ``bounds`` rule). Greedy plays the mean.

    Args:
        features: The fitted state feature map ``phi``.
        params: The fitted mean map and covariance.
        model: The model that fitted them (the box and the bounds rule).
        seed: Seed of the generator that samples actions when not greedy.

    """

    def __init__(
        self, features: FeatureMap, params: GaussianParams, model: GaussianModel, seed: int
    ) -> None:
        super().__init__(model.low.astype(np.float32), model.high.astype(np.float32), seed=seed)
        self.features, self.params, self.model = features, params, model
        self._chol = np.linalg.cholesky(params.covariance)

    def mean_action(self, observations: np.ndarray) -> np.ndarray:
        """Return the mean mapped into the box, ``(N, A)``."""
        return self.model.to_actions(self.features.transform(observations) @ self.params.mean_map)

    def draw_action(self, observations: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return ``mean + L z`` (``Σ = L Lᵀ``, ``z`` standard normal) mapped into the box."""
        mean = self.features.transform(observations) @ self.params.mean_map
        noise = rng.standard_normal(mean.shape) @ self._chol.T
        return self.model.to_actions(mean + noise)
