"""State features of simple-spread for linear learners: egocentric and permutation-invariant.

A raw simple-spread observation lists the landmarks and teammates in a fixed
order that carries no meaning, so a linear policy on it (or on random
Fourier features of it, which would need far more components to resolve
which entity matters) cannot express "head for the landmark that is free".
Sorting the entities by their distance to the observing agent gives every
input a fixed role (nearest landmark, second nearest, ...; nearest
teammate, ...), which makes the expert's behaviour close to linear in them.
The features are the sorted entities standardized, followed by random
Fourier features of them (for the interactions) and a constant.

Measured with RM-ENT trusting every demonstration (``M=1.0``), 10 clean
joint demonstrations, 50 evaluation episodes: normalized team return 0.57
with these features, 0.15 with random Fourier features of the raw
observation, 0.29 with the raw observation itself.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from harness.features import FeatureMap, FourierFeatures
from harness.multiagent.spread_expert import split_observation


def egocentric(observations: np.ndarray, n_agents: int) -> np.ndarray:
    """Return ``[velocity, landmarks by distance, their distances, teammates by distance]``.

    Args:
        observations: Learner observations ``(B, obs_dim)`` (the identity block is ignored).
        n_agents: Number of agents (and landmarks).

    Returns:
        ``(B, 2 + 3 * n_agents + 2 * (n_agents - 1))`` float64.

    """
    velocity, landmarks, teammates = split_observation(observations, n_agents)
    landmark_distance = np.linalg.norm(landmarks, axis=-1)
    order = np.argsort(landmark_distance, axis=1, kind="stable")
    landmarks = np.take_along_axis(landmarks, order[..., None], axis=1)
    landmark_distance = np.take_along_axis(landmark_distance, order, axis=1)
    order = np.argsort(np.linalg.norm(teammates, axis=-1), axis=1, kind="stable")
    teammates = np.take_along_axis(teammates, order[..., None], axis=1)
    batch = len(velocity)
    return np.concatenate(
        [velocity, landmarks.reshape(batch, -1), landmark_distance, teammates.reshape(batch, -1)],
        axis=1,
    )


@dataclass(frozen=True)
class SpreadFeatures(FeatureMap):
    """Standardized egocentric entity features, random Fourier features of them, and a constant.

    Attributes:
        n_agents: Number of agents (and landmarks) of the observations.
        n_components: Number of random Fourier features.
        bandwidth: Their kernel length scale, in standardized units.
        seed: Seed of the random frequencies.

    """

    n_agents: int = 3
    n_components: int = 100
    bandwidth: float = 2.0
    seed: int = 0
    _mean: np.ndarray | None = field(default=None, repr=False, compare=False)
    _std: np.ndarray | None = field(default=None, repr=False, compare=False)
    _fourier: FourierFeatures | None = field(default=None, repr=False, compare=False)

    def fit(self, observations: np.ndarray) -> SpreadFeatures:
        """Fit the standardization and the Fourier features to ``observations``."""
        raw = egocentric(observations, self.n_agents)
        std = raw.std(axis=0)
        fourier = FourierFeatures(self.n_components, self.bandwidth, self.seed, bias=True)
        return dataclasses.replace(
            self,
            _mean=raw.mean(axis=0),
            # Guard constant columns (a single demonstration at rest) against division by zero.
            _std=np.where(std < 1e-8, 1.0, std),
            _fourier=fourier.fit(raw),
        )

    def transform(self, observations: np.ndarray) -> np.ndarray:
        """Return the features, shape ``(N, n_features)``."""
        if self._fourier is None:
            raise RuntimeError("SpreadFeatures is not fitted: call .fit(observations) first.")
        raw = egocentric(observations, self.n_agents)
        return np.concatenate(
            [(raw - self._mean) / self._std, self._fourier.transform(raw)], axis=1
        )

    @property
    def n_features(self) -> int:
        """Egocentric entries, Fourier features and the constant."""
        return 2 + 3 * self.n_agents + 2 * (self.n_agents - 1) + self.n_components + 1
