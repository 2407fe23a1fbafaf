"""Every registered learner honours the Learner contract on a tiny task."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv

from harness import FitResult, plugins
from harness.demos import generate

# Two of FEM's and GTAL's 5,000-step iterations: enough to exercise the loop, still fast.
BUDGET = 10_000


@pytest.fixture(scope="module")
def grid():
    spec = plugins.get_env("gridworld")
    return spec, generate(spec, 3, seed=0)


@pytest.mark.parametrize("name", plugins.learners.names())
def test_learner_fits_predicts_and_is_deterministic(name: str, grid) -> None:
    spec, demos = grid
    task = spec.task(env_step_budget=BUDGET)
    results = [plugins.make_learner(name).fit(demos.trajectories, task, seed=7) for _ in range(2)]

    for result in results:
        assert isinstance(result, FitResult)
        assert result.fit_seconds > 0
        assert 0 <= result.env_steps <= BUDGET * 1.1
        if result.weights is not None:
            assert result.weights.shape == (len(demos),)

    observations = np.arange(spec.spaces[0].n)
    actions = [r.policy.predict(observations, deterministic=True)[0] for r in results]
    assert actions[0].shape == (len(observations),)
    assert np.all((actions[0] >= 0) & (actions[0] < spec.spaces[1].n))
    np.testing.assert_array_equal(actions[0], actions[1])

    venv = DummyVecEnv([spec.make_env])
    venv.seed(0)
    returns, _ = evaluate_policy(
        results[0].policy, venv, n_eval_episodes=2, return_episode_rewards=True
    )
    assert len(returns) == 2 and all(-spec.horizon <= r <= 0 for r in returns)
