from __future__ import annotations

import re

import numpy as np
import pytest

from harness import Demonstrations
from harness.multiagent.sharing import (
    JointEpisode,
    TeamLayout,
    add_agent_id,
    agent_trajectories,
    joint_episodes,
    to_demonstrations,
)


def _episode(steps: int = 2) -> JointEpisode:
    # Agent k observes [k, t] at step t and plays action k + t.
    obs = np.array([[[k, t] for t in range(steps + 1)] for k in range(3)], dtype=np.float32)
    acts = np.array([[k + t for t in range(steps)] for k in range(3)])
    rews = np.array([[-(k + 1.0)] * steps for k in range(3)])
    return JointEpisode(("a", "b", "c"), obs, acts, rews)


def test_add_agent_id_appends_the_one_hot_identity() -> None:
    out = add_agent_id(np.array([[5.0, 6.0], [7.0, 8.0]], dtype=np.float32), 1, 3)
    np.testing.assert_array_equal(out, [[5, 6, 0, 1, 0], [7, 8, 0, 1, 0]])
    assert out.dtype == np.float32


def test_agent_trajectories_keep_each_agents_observation_action_pairs() -> None:
    trajectories = agent_trajectories(_episode())
    for k, t in enumerate(trajectories):
        np.testing.assert_array_equal(t.obs[:, :2], [[k, 0], [k, 1], [k, 2]])
        np.testing.assert_array_equal(t.obs[:, 2:], np.tile(np.eye(3)[k], (3, 1)))
        np.testing.assert_array_equal(t.acts, [k, k + 1])
        np.testing.assert_array_equal(t.rews, [-(k + 1.0)] * 2)
        assert t.rews.dtype == np.float64 and t.terminal is False


def test_team_return_sums_every_agents_rewards() -> None:
    assert _episode().team_return == -12.0


def test_joint_episodes_inverts_to_demonstrations() -> None:
    episodes = [_episode(2), _episode(3)]
    demos = to_demonstrations(episodes, env="toy", seed=1, episode_seeds=[10, 11])
    assert demos.info["team"] == {
        "agents": ["a", "b", "c"],
        "episode": [0, 0, 0, 1, 1, 1],
        "agent": [0, 1, 2, 0, 1, 2],
    }
    assert demos.aligned_episode_seeds() == [10, 10, 10, 11, 11, 11]
    for original, rebuilt in zip(episodes, joint_episodes(demos), strict=True):
        np.testing.assert_array_equal(rebuilt.observations, original.observations)
        np.testing.assert_array_equal(rebuilt.actions, original.actions)
        np.testing.assert_array_equal(rebuilt.rewards, original.rewards)


def test_generated_pairs_replay_in_the_parallel_environment(spread, clean) -> None:
    # Observation t and action t of every agent are aligned: replaying the recorded joint
    # actions from the recorded reset seed reproduces every observation.
    seeds = clean.aligned_episode_seeds()
    for e, episode in enumerate(joint_episodes(clean)):
        env = spread.make_parallel_env()
        observations, _ = env.reset(seed=seeds[3 * e])
        for t in range(len(episode)):
            for k, agent in enumerate(spread.agents):
                np.testing.assert_array_equal(observations[agent], episode.observations[k, t])
            actions = {a: int(episode.actions[k, t]) for k, a in enumerate(spread.agents)}
            observations, rewards, *_ = env.step(actions)
            for k, agent in enumerate(spread.agents):
                assert rewards[agent] == episode.rewards[k, t]
        env.close()
        assert len(episode) == spread.horizon


def test_identity_blocks_name_the_agent_of_each_trajectory(clean) -> None:
    layout = TeamLayout.of(clean)
    for i, trajectory in enumerate(clean.trajectories):
        np.testing.assert_array_equal(
            trajectory.obs[:, -3:], np.tile(np.eye(3)[layout.agent[i]], (26, 1))
        )


def _with_team(demos: Demonstrations, team: dict) -> Demonstrations:
    return Demonstrations(demos.trajectories, demos.corrupted, demos.env, info={"team": team})


def test_layout_errors_name_the_problem() -> None:
    demos = to_demonstrations([_episode()], env="toy", seed=0)
    agents = ["a", "b", "c"]
    with pytest.raises(ValueError, match=re.escape("have no team layout in info['team']")):
        TeamLayout.of(Demonstrations(demos.trajectories, demos.corrupted, "toy"))
    with pytest.raises(ValueError, match=re.escape("info['team'] of 'toy' lacks ['agent']")):
        TeamLayout.of(_with_team(demos, {"agents": agents, "episode": [0, 0, 0]}))
    with pytest.raises(
        ValueError, match=re.escape("info['team']['agent'] has 2 entries, but there are 3")
    ):
        TeamLayout.of(_with_team(demos, {"agents": agents, "episode": [0, 0, 0], "agent": [0, 1]}))
    with pytest.raises(
        ValueError, match=re.escape("trajectories 0 and 2 are both agent 0 of joint episode 0")
    ):
        TeamLayout.of(
            _with_team(demos, {"agents": agents, "episode": [0, 0, 0], "agent": [0, 1, 0]})
        )
    with pytest.raises(ValueError, match=re.escape("joint episode 0 lacks agents [2]")):
        TeamLayout.of(
            _with_team(demos, {"agents": agents, "episode": [0, 1, 0], "agent": [0, 0, 1]})
        )


def test_joint_episodes_rejects_a_trajectory_of_the_wrong_agent() -> None:
    demos = to_demonstrations([_episode()], env="toy", seed=0)
    swapped = _with_team(
        demos, {"agents": ["a", "b", "c"], "episode": [0, 0, 0], "agent": [1, 0, 2]}
    )
    with pytest.raises(
        ValueError,
        match=re.escape("Trajectory 1 is agent 0 of joint episode 0, but its observations"),
    ):
        joint_episodes(swapped)


def test_joint_episode_checks_its_shapes() -> None:
    good = _episode()
    with pytest.raises(
        ValueError, match=re.escape("observations have shape (3, 2, 2), expected (3, 3, obs_dim)")
    ):
        JointEpisode(good.agents, good.observations[:, :2], good.actions, good.rewards)
