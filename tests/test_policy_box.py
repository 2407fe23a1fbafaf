"""harness.policy.BoxPolicy: continuous actions through the one ``predict``."""

from __future__ import annotations

import re

import numpy as np
import pytest

from harness.policy import BoxPolicy


class Linear(BoxPolicy):
    """Mean ``3 * obs[:, :1]``; sampled actions add standard normal noise."""

    def mean_action(self, observations: np.ndarray) -> np.ndarray:
        return 3.0 * observations[:, :1]

    def draw_action(self, observations: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return self.mean_action(observations) + rng.standard_normal((len(observations), 1))


LOW, HIGH = np.array([-1.0], np.float32), np.array([2.0], np.float32)


def test_greedy_is_the_mean_clipped_to_the_box_in_the_bounds_dtype() -> None:
    policy = Linear(LOW, HIGH)
    actions, state = policy.predict(
        np.array([[0.1, 9.0], [5.0, 0.0], [-5.0, 0.0]]), deterministic=True
    )
    assert state is None and actions.dtype == np.float32 and actions.shape == (3, 1)
    np.testing.assert_array_equal(actions, np.array([[0.3], [2.0], [-1.0]], np.float32))


def test_samples_are_clipped_and_reproducible_from_the_seed() -> None:
    obs = np.zeros((500, 2))
    draws = Linear(LOW, HIGH, seed=4).predict(obs)[0]
    assert draws.min() == -1.0 and draws.max() <= 2.0
    # P(z < -1) = 0.159 of the draws are clipped to the lower bound.
    assert (draws == -1.0).mean() == pytest.approx(0.159, abs=0.05)
    np.testing.assert_array_equal(draws, Linear(LOW, HIGH, seed=4).predict(obs)[0])
    single = Linear(LOW, HIGH, observation_shape=(2,)).predict(
        np.array([0.5, 0.0]), deterministic=True
    )[0]
    np.testing.assert_array_equal(single, np.array([1.5], np.float32))


def test_unseeded_sampling_and_bad_bounds_are_refused() -> None:
    with pytest.raises(RuntimeError, match=re.escape("Linear was built without a seed")):
        Linear(LOW, HIGH).predict(np.zeros((1, 2)))
    with pytest.raises(ValueError, match=re.escape("finite bounds of one shape with low <= high")):
        Linear(np.array([1.0]), np.array([0.0]))
    with pytest.raises(ValueError, match=re.escape("finite bounds of one shape with low <= high")):
        Linear(np.array([-np.inf]), np.array([0.0]))
    with pytest.raises(
        NotImplementedError, match=re.escape("BoxPolicy must implement mean_action")
    ):
        BoxPolicy(LOW, HIGH).predict(np.zeros((1, 2)), deterministic=True)
