from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest

from harness import plugins
from harness.learners.linear_cost import LinearCostFeatures, LinearReward, RunningShift
from harness.learners.policies import Standardization

BOX = gym.spaces.Box(-10.0, 10.0, (1,))


def box_features() -> LinearCostFeatures:
    # Expert observations 1 and 3: mean 2, std 1.
    standardization = Standardization.fit(np.array([[1.0], [3.0]]), BOX)
    return LinearCostFeatures(BOX, standardization, n_actions=2)


def test_features_fill_the_slot_of_the_taken_action():
    phi = box_features()(np.array([[1.0], [4.0]]), np.array([1, 0]))
    np.testing.assert_allclose(
        phi,
        [
            [0.0, 0.0, -1.0, 1e-4, 1.0],  # z = -1 in action 1's slot
            [2.0, 4e-4, 0.0, 0.0, 1.0],  # z = 2 in action 0's slot
        ],
    )


def test_feature_dimension_counts_blocks_and_the_constant():
    cartpole = plugins.get_env("cartpole")
    obs_space, _ = cartpole.spaces
    standardization = Standardization.fit(obs_space.sample()[None].repeat(3, 0), obs_space)
    assert LinearCostFeatures(obs_space, standardization, 2).dim == 2 * 2 * 4 + 1


def test_discrete_observations_are_one_hot_before_standardizing():
    space = gym.spaces.Discrete(3)
    standardization = Standardization.fit(np.array([0, 0, 1, 1]), space)
    features = LinearCostFeatures(space, standardization, n_actions=1)
    # Cell 2 never occurs: mean 0 and the guarded std 1 leave its indicator at 1.
    phi = features(np.array([2]), np.array([0]))
    np.testing.assert_allclose(phi[0, [0, 1, 2]], [-1.0, -1.0, 1.0])


def test_expectation_is_the_plain_mean():
    features = box_features()
    obs, acts = np.array([[1.0], [3.0], [3.0]]), np.array([0, 0, 1])
    np.testing.assert_allclose(features.expectation(obs, acts), features(obs, acts).mean(axis=0))
    np.testing.assert_allclose(features.expectation(obs, acts)[-1], 1.0)


def _shifted_rewards(env: str, seed: int) -> tuple[np.ndarray, RunningShift]:
    spec = plugins.get_env(env)
    obs_space, act_space = spec.spaces
    rng = np.random.default_rng(seed)
    obs = np.stack([obs_space.sample() for _ in range(40)])
    standardization = Standardization.fit(obs, obs_space)
    features = LinearCostFeatures(obs_space, standardization, int(act_space.n))
    reward = LinearReward(
        features, rng.standard_normal(features.dim), RunningShift(spec.task().episode_end)
    )
    chunks = [
        reward(obs[i : i + 8], rng.integers(act_space.n, size=8), obs[i : i + 8], None)
        for i in range(0, 40, 8)
    ]
    return np.concatenate(chunks), reward.shift


def test_mountaincar_rewards_are_shifted_to_be_non_positive():
    rewards, shift = _shifted_rewards("mountaincar", 0)
    assert shift.episode_end == "success"
    assert rewards.max() <= 0.0 and rewards.min() < 0.0


def test_cartpole_rewards_are_shifted_to_be_non_negative():
    rewards, shift = _shifted_rewards("cartpole", 0)
    assert shift.episode_end == "failure"
    assert rewards.min() >= 0.0 and rewards.max() > 0.0


def test_running_bound_persists_and_only_grows():
    shift = RunningShift("success")
    np.testing.assert_allclose(shift(np.array([1.0, 3.0])), [-2.0, 0.0])
    np.testing.assert_allclose(shift(np.array([2.0])), [-1.0])  # the bound stays 3
    np.testing.assert_allclose(shift(np.array([5.0, 4.0])), [0.0, -1.0])
    assert shift.bound == 5.0


def test_running_minimum_for_failure_tasks():
    shift = RunningShift("failure")
    np.testing.assert_allclose(shift(np.array([-1.0, 2.0])), [0.0, 3.0])
    np.testing.assert_allclose(shift(np.array([0.0, -3.0])), [3.0, 0.0])


def test_horizon_tasks_are_not_shifted():
    np.testing.assert_array_equal(RunningShift("horizon")(np.array([1.0, -2.0])), [1.0, -2.0])


def test_unknown_episode_end_is_rejected():
    with pytest.raises(ValueError, match=re.escape("got 'never'")):
        RunningShift("never")
