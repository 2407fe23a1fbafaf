"""The adversary of apprenticeship learning: which linear reward it picks each iteration.

Apprenticeship learning alternates a policy step with a reward step. The
reward step sees the feature gap ``g = mu_expert - mu_policy`` (feature
expectations of the expert and of the current policy's samples) and picks,
from its reward class, the weights under which the policy looks worst
against the expert:

* :class:`L2Ball` (FEM, feature expectation matching): the unit l2 ball;
  the best response is ``w = g / ||g||``.
* :class:`SimplexBestResponse` (GTAL as in Ho et al.'s code): the simplex
  over the doubled features ``[phi, -phi]``; the best response is the single
  signed coordinate where the expert beats the policy by the most.
* :class:`MultiplicativeWeights` (MWAL, Syed and Schapire 2007): the same
  simplex, moved by multiplicative weights instead of jumping to a vertex.

Each class maps its own weights to a vector ``v`` over ``phi``, already
divided by the number of coordinates as in the original code, so the reward
is ``r(s, a) = v . phi(s, a)``.
"""

from __future__ import annotations

import abc

import numpy as np


class RewardClass(abc.ABC):
    """A set of linear rewards and the adversary's update within it."""

    @abc.abstractmethod
    def initial(self, dim: int, rng: np.random.Generator) -> np.ndarray:
        """Return the first weights for features of dimension ``dim``."""

    @abc.abstractmethod
    def update(self, weights: np.ndarray, gap: np.ndarray) -> np.ndarray:
        """Return the next weights given the gap ``mu_expert - mu_policy``, shape ``(dim,)``."""

    @abc.abstractmethod
    def margin(self, gap: np.ndarray) -> float:
        """Return ``max_w w . gap`` over the class: how far the policy trails the expert."""

    @abc.abstractmethod
    def reward_weights(self, weights: np.ndarray) -> np.ndarray:
        """Return ``v`` over ``phi`` such that the reward is ``v . phi(s, a)``."""


class L2Ball(RewardClass):
    """Rewards ``w . phi / dim`` with ``||w||_2 <= 1`` (FEM)."""

    def initial(self, dim: int, rng: np.random.Generator) -> np.ndarray:
        """Return a uniformly random unit vector."""
        w = rng.standard_normal(dim)
        return w / np.linalg.norm(w)

    def update(self, weights: np.ndarray, gap: np.ndarray) -> np.ndarray:
        """Return ``gap / ||gap||`` (unchanged weights if the gap is exactly 0)."""
        norm = float(np.linalg.norm(gap))
        return weights if norm == 0.0 else gap / norm

    def margin(self, gap: np.ndarray) -> float:
        """Return ``||gap||_2``."""
        return float(np.linalg.norm(gap))

    def reward_weights(self, weights: np.ndarray) -> np.ndarray:
        """Return ``w / dim``."""
        return weights / len(weights)


def _doubled(gap: np.ndarray) -> np.ndarray:
    return np.concatenate([gap, -gap])


class SimplexBestResponse(RewardClass):
    """Rewards ``w . [phi, -phi] / (2 dim)`` with ``w`` a vertex of the simplex (GTAL)."""

    def initial(self, dim: int, rng: np.random.Generator) -> np.ndarray:
        """Return a uniformly random vertex of the doubled simplex."""
        w = np.zeros(2 * dim)
        w[rng.integers(2 * dim)] = 1.0
        return w

    def update(self, weights: np.ndarray, gap: np.ndarray) -> np.ndarray:
        """Return the vertex of the largest doubled gap (the first one on ties)."""
        w = np.zeros(2 * len(gap))
        w[int(np.argmax(_doubled(gap)))] = 1.0
        return w

    def margin(self, gap: np.ndarray) -> float:
        """Return ``max_j |gap_j|``."""
        return float(np.max(np.abs(gap)))

    def reward_weights(self, weights: np.ndarray) -> np.ndarray:
        """Return ``(w_+ - w_-) / (2 dim)`` over ``phi``."""
        dim = len(weights) // 2
        return (weights[:dim] - weights[dim:]) / len(weights)


class MultiplicativeWeights(SimplexBestResponse):
    """The simplex of GTAL, updated by multiplicative weights (MWAL).

    Args:
        step: Learning rate ``eta`` of ``w <- w * exp(eta * [gap, -gap])``, renormalized.

    """

    def __init__(self, step: float) -> None:
        if not step > 0:
            raise ValueError(f"The multiplicative-weights step must be > 0, got {step}.")
        self.step = step

    def initial(self, dim: int, rng: np.random.Generator) -> np.ndarray:
        """Return the uniform weights (MWAL's start; the reward is 0 until the first update)."""
        return np.full(2 * dim, 1.0 / (2 * dim))

    def update(self, weights: np.ndarray, gap: np.ndarray) -> np.ndarray:
        """Raise the weight of coordinates where the expert is ahead, then renormalize."""
        exponent = self.step * _doubled(gap)
        # Subtracting the maximum leaves the normalized result unchanged and avoids overflow.
        w = weights * np.exp(exponent - exponent.max())
        return w / w.sum()
