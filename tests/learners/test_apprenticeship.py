from __future__ import annotations

import re
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

from harness import plugins
from harness.evaluation import evaluate
from harness.learners.apprenticeship import (
    FEM,
    GTAL,
    ApprenticeshipOptions,
    _ApprenticeshipCallback,
)
from harness.learners.linear_cost import LinearCostFeatures, LinearReward, RunningShift
from harness.learners.policies import Standardization
from harness.learners.reward_classes import L2Ball, SimplexBestResponse

GRID = plugins.get_env("gridworld")
# 4 envs x 125 steps: five iterations in a budget of 2600 steps.
SMALL = {"steps_per_iteration": 500, "n_envs": 4, "critic_batch_size": 125}


def test_fem_and_gtal_are_registered():
    assert plugins.learners.load("fem") is FEM
    assert plugins.learners.load("gtal") is GTAL


@pytest.mark.parametrize("learner", [FEM, GTAL])
def test_fits_the_grid_within_the_budget(learner, grid_demos):
    result = learner(SMALL).fit(grid_demos, GRID.task(env_step_budget=2600), seed=0)
    d = result.diagnostics
    assert result.env_steps == 2500 and d["iterations"] == 5 and d["steps_per_iteration"] == 500
    assert d["inner_loop"] == "trpo" and d["feature_dim"] == 4 * 2 * 25 + 1
    assert d["curve"]["env_steps"] == [500, 1000, 1500, 2000, 2500]
    assert len(d["curve"]["mean_return"]) == len(d["curve"]["margin"]) == 5
    # Every grid episode returns minus its length, at most the 25-step horizon.
    assert all(-25 <= r <= -8 for r in d["curve"]["mean_return"])
    actions, _ = result.policy.predict(np.arange(25), deterministic=True)
    assert actions.shape == (25,) and set(actions) <= {0, 1, 2, 3}


def test_fem_learns_the_grid_path(grid_demos):
    result = FEM(SMALL).fit(grid_demos, GRID.task(env_step_budget=5000), seed=0)
    np.testing.assert_array_equal(evaluate(result.policy, GRID, episodes=2, seed=0).returns, -8.0)


def test_ppo_inner_loop_and_mwal_update(grid_demos):
    options = {**SMALL, "inner_loop": "ppo", "update": "mwal", "mwal_step": 2.0}
    result = GTAL(options).fit(grid_demos, GRID.task(env_step_budget=1000), seed=0)
    assert result.diagnostics["inner_loop"] == "ppo"
    assert result.diagnostics["reward_class"] == "MultiplicativeWeights"
    assert result.env_steps == 1000


def test_cartpole_box_observations(cartpole_demos):
    spec = plugins.get_env("cartpole")
    result = FEM({"steps_per_iteration": 1000, "n_envs": 2, "critic_batch_size": 100}).fit(
        cartpole_demos, spec.task(env_step_budget=2000), seed=0
    )
    assert result.env_steps == 2000
    assert result.diagnostics["episode_end"] == "failure"
    # Surviving pays on CartPole: the running minimum is subtracted.
    assert result.diagnostics["reward_bound"] < 0
    assert all(r is not None and r > 0 for r in result.diagnostics["curve"]["mean_return"])
    actions, _ = result.policy.predict(np.asarray(cartpole_demos[0].obs[:5]), deterministic=True)
    assert actions.shape == (5,)


def test_same_seed_same_fit(grid_demos):
    task = GRID.task(env_step_budget=1000)
    a = GTAL(SMALL).fit(grid_demos, task, seed=1)
    b = GTAL(SMALL).fit(grid_demos, task, seed=1)
    assert a.diagnostics["curve"] == b.diagnostics["curve"]
    cells = np.arange(25)
    np.testing.assert_array_equal(
        a.policy.action_probabilities(cells), b.policy.action_probabilities(cells)
    )


def test_env_steps_option_lowers_the_budget(grid_demos):
    result = FEM({**SMALL, "env_steps": 1200}).fit(
        grid_demos, GRID.task(env_step_budget=10_000), seed=0
    )
    assert result.env_steps == 1000


def test_min_iterations_shrinks_the_batch_of_a_short_budget(grid_demos):
    # 2600 steps hold 5 batches of 500; 10 iterations need batches of 260 -> 65 steps x 4 envs.
    result = FEM({**SMALL, "min_iterations": 10}).fit(
        grid_demos, GRID.task(env_step_budget=2600), seed=0
    )
    d = result.diagnostics
    assert (d["steps_per_iteration"], d["iterations"], result.env_steps) == (260, 10, 2600)
    # A budget that already holds enough batches keeps the paper's batch size.
    kept = FEM({**SMALL, "min_iterations": 2}).fit(
        grid_demos, GRID.task(env_step_budget=1000), seed=0
    )
    assert (kept.diagnostics["steps_per_iteration"], kept.diagnostics["iterations"]) == (500, 2)
    with pytest.raises(ValueError, match="min_iterations must be >= 1, got 0"):
        FEM({**SMALL, "min_iterations": 0}).fit(grid_demos, GRID.task(env_step_budget=1000), seed=0)


def test_the_iteration_plan_is_the_batches_the_fit_takes() -> None:
    # The suites' 100,000 steps: 20 batches of 625 steps x 8 envs, with or without
    # min_iterations = 20 (5,000 pairs already make 20 batches).
    assert ApprenticeshipOptions().iteration_plan(100_000) == (625, 20)
    assert ApprenticeshipOptions(min_iterations=20).iteration_plan(100_000) == (625, 20)
    # The grid world's 20,000: 4 paper batches, or 20 of 1,000 pairs (125 x 8).
    assert ApprenticeshipOptions().iteration_plan(20_000) == (625, 4)
    assert ApprenticeshipOptions(min_iterations=20).iteration_plan(20_000) == (125, 20)
    # A budget below one batch holds no iteration.
    assert ApprenticeshipOptions().iteration_plan(4_999) == (625, 0)


def test_a_budget_below_one_iteration_is_rejected(grid_demos):
    message = (
        "FEM has a budget of 400 environment steps (task 'gridworld' allows 400, option "
        "env_steps=None), less than one iteration of 500 steps (125 steps x 4 envs)."
    )
    with pytest.raises(ValueError, match=re.escape(message)):
        FEM(SMALL).fit(grid_demos, GRID.task(env_step_budget=400), seed=0)


def _callback(reward_class):
    """A callback over 1-d Box features with expert observations 1 and 3 (z = -1, +1)."""
    space = gym.spaces.Box(-10.0, 10.0, (1,))
    features = LinearCostFeatures(
        space, Standardization.fit(np.array([[1.0], [3.0]]), space), n_actions=2
    )
    mu_expert = features.expectation(np.array([[1.0], [3.0]]), np.array([0, 1]))
    weights = reward_class.initial(features.dim, np.random.default_rng(0))
    reward = LinearReward(features, reward_class.reward_weights(weights), RunningShift("success"))
    callback = _ApprenticeshipCallback(features, mu_expert, reward_class, weights, reward)
    # A rollout buffer of 2 steps x 2 envs, shaped as SB3 stores it: the policy
    # always plays action 0, at z = -1, +1, +1, +3.
    buffer = SimpleNamespace(
        observations=np.array([[[1.0], [3.0]], [[3.0], [5.0]]], dtype=np.float32),
        actions=np.zeros((2, 2, 1), dtype=np.float32),
    )
    callback.model = SimpleNamespace(rollout_buffer=buffer, num_timesteps=4)
    return callback, reward


def test_fem_refit_matches_the_hand_computed_weights():
    callback, reward = _callback(L2Ball())
    callback._returns = [-3.0, -5.0]
    callback._on_rollout_end()
    # phi = [z, 1e-4 z^2 | slot of action 1 | 1]
    # mu_expert = [-0.5, 0.5e-4, 0.5, 0.5e-4, 1]; mu_policy = [1, 3e-4, 0, 0, 1]
    gap = np.array([-1.5, -2.5e-4, 0.5, 0.5e-4, 0.0])
    np.testing.assert_allclose(callback.weights, gap / np.linalg.norm(gap))
    np.testing.assert_allclose(reward.weights, gap / np.linalg.norm(gap) / 5)
    assert callback.curve == {
        "env_steps": [4],
        "mean_return": [-4.0],
        "episodes": [2],
        "margin": [pytest.approx(np.linalg.norm(gap))],
    }


def test_gtal_refit_matches_the_hand_computed_weights():
    callback, reward = _callback(SimplexBestResponse())
    callback._on_rollout_end()
    # Doubled gap [-1.5, -2.5e-4, 0.5, 0.5e-4, 0, 1.5, ...]: the best is -phi_0.
    expected = np.zeros(10)
    expected[5] = 1.0
    np.testing.assert_array_equal(callback.weights, expected)
    np.testing.assert_allclose(reward.weights, [-0.1, 0, 0, 0, 0])
    assert callback.curve["mean_return"] == [None]
    assert callback.curve["margin"] == [pytest.approx(1.5)]
