from __future__ import annotations

import dataclasses
import re

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from harness import plugins
from harness.demos import episode_seeds, generate, load, rollouts, save
from harness.multiagent.rollout import rollout_joint
from harness.multiagent.simple_spread import SIMPLE_SPREAD
from harness.multiagent.spec import MultiAgentEnvSpec
from harness.multiagent.spread_features import SpreadFeatures


def test_simple_spread_is_registered_as_a_pettingzoo_spec(spread) -> None:
    assert spread is SIMPLE_SPREAD
    assert isinstance(spread, MultiAgentEnvSpec) and spread.kind == "pettingzoo"
    assert spread.agents == ("agent_0", "agent_1", "agent_2") and spread.n_agents == 3


def test_learners_see_one_agent_with_its_identity(spread) -> None:
    task = spread.task(env_step_budget=100)
    assert task.observation_space.shape == (21,)
    np.testing.assert_array_equal(task.observation_space.low[18:], [0, 0, 0])
    np.testing.assert_array_equal(task.observation_space.high[18:], [1, 1, 1])
    assert task.action_space == gym.spaces.Discrete(5)
    assert (task.horizon, task.episode_end, task.env_step_budget) == (25, "horizon", 100)
    assert isinstance(task.features, SpreadFeatures)


def test_generate_dispatches_and_is_reproducible(spread) -> None:
    first = generate(spread, 3, seed=2)
    second = spread.generate(3, seed=2)
    assert len(first) == 9 and first.env == "simple-spread" and first.seed == 2
    assert first.info == second.info
    assert first.info["policy"] == "expert" and first.info["deterministic"] is False
    for a, b in zip(first.trajectories, second.trajectories, strict=True):
        np.testing.assert_array_equal(a.obs, b.obs)
        np.testing.assert_array_equal(a.acts, b.acts)
        assert a.obs.dtype == np.float32 and a.acts.dtype == np.int64
    # Prefixes agree: the first k joint episodes of n are those of k.
    np.testing.assert_array_equal(
        spread.generate(1, seed=2).trajectories[2].acts, first.trajectories[2].acts
    )


def test_generate_needs_a_demonstration(spread) -> None:
    with pytest.raises(ValueError, match=re.escape("Need at least one demonstration, got n=0.")):
        spread.generate(0, seed=0)


def test_demonstrations_survive_save_and_load(spread, clean, tmp_path) -> None:
    loaded = load(save(clean, tmp_path / "spread"), spread)
    assert loaded.info == clean.info
    for a, b in zip(loaded.trajectories, clean.trajectories, strict=True):
        np.testing.assert_array_equal(a.obs, b.obs)
        np.testing.assert_array_equal(a.acts, b.acts)


def test_spec_rejects_a_missing_parallel_env_and_a_wrong_kind() -> None:
    kwargs = dict(name="x", gym_id="x", horizon=5, description="", expert="m:f")
    with pytest.raises(ValueError, match=re.escape("MultiAgentEnvSpec 'x' needs parallel_env")):
        MultiAgentEnvSpec(**kwargs)
    with pytest.raises(
        ValueError, match=re.escape("MultiAgentEnvSpec 'x' must have kind 'pettingzoo'.")
    ):
        MultiAgentEnvSpec(**kwargs, kind="gymnasium", parallel_env="m:f")


def test_spec_without_adversary_says_so() -> None:
    plain = dataclasses.replace(SIMPLE_SPREAD, adversary=None)
    with pytest.raises(
        ValueError, match=re.escape("Environment 'simple-spread' declares no adversarial policy.")
    ):
        plain.load_adversary(0)


@pytest.mark.filterwarnings("ignore:.*infinity")
def test_agent_view_is_a_gymnasium_env_of_one_agent_among_experts(spread) -> None:
    env = spread.make_env()
    check_env(env.unwrapped, skip_render_check=True)
    drawn = set()
    for seed in range(12):
        obs, info = env.reset(seed=seed)
        drawn.add(info["agent"])
        np.testing.assert_array_equal(obs[18:], np.eye(3)[info["agent"]])
    assert drawn == {0, 1, 2}
    steps, done = 0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        steps, done = steps + 1, terminated or truncated
    assert steps == 25 and truncated and not terminated
    env.close()


def test_agent_view_with_an_expert_learner_replays_the_expert_team(spread) -> None:
    # When the learner acts like the (greedy) expert, the view's episode is the expert team's.
    expert = spread.load_expert(0)
    single = rollouts(spread, expert, 1, seed=3, deterministic=True)[0]
    joint = rollout_joint(spread, [[expert] * 3], episode_seeds(3, 1), deterministic=True)[0]
    agent = int(np.argmax(single.obs[0, 18:]))
    np.testing.assert_array_equal(single.obs[:, :18], joint.observations[agent])
    np.testing.assert_array_equal(single.acts, joint.actions[agent])
    np.testing.assert_allclose(single.rews, joint.rewards[agent])


def test_interactive_learners_run_on_the_agent_view(spread, clean) -> None:
    result = plugins.make_learner("fem", {"steps_per_iteration": 500, "n_envs": 2}).fit(
        clean.trajectories, spread.task(env_step_budget=1000), seed=0
    )
    assert 0 < result.env_steps <= 1000
    action, _ = result.policy.predict(clean.trajectories[0].obs[:3], deterministic=True)
    assert action.shape == (3,)
