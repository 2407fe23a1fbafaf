from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from harness.demos import episode_seeds, generate, policy_seed, rollouts
from harness.multiagent.centralized import (
    decode_actions,
    encode_actions,
    joint_trajectory,
    split_joint_trajectory,
)
from harness.multiagent.sharing import joint_episodes


def test_joint_actions_are_base_m_numbers_with_agent_0_least_significant() -> None:
    assert encode_actions(np.array([1, 2, 3]), 5) == 1 + 2 * 5 + 3 * 25
    every = np.arange(125)
    np.testing.assert_array_equal(encode_actions(decode_actions(every, 3, 5), 5), every)


def test_reversing_the_joint_action_reverses_every_agents_action() -> None:
    joint = np.arange(125)
    np.testing.assert_array_equal(
        decode_actions(124 - joint, 3, 5), 4 - decode_actions(joint, 3, 5)
    )


# MPE declares unbounded observations, which the checker flags.
@pytest.mark.filterwarnings("ignore:.*infinity")
def test_centralized_spec_shares_name_spaces_and_references_with_the_team(spread) -> None:
    view = spread.centralized
    obs_space, act_space = view.spaces
    assert view.name == spread.name and view.kind == "gymnasium"
    assert obs_space.shape == (63,) and act_space.n == 125
    assert view.reference == spread.reference
    check_env(view.make_env().unwrapped, skip_render_check=True)


def test_centralized_expert_rollouts_are_the_teams_joint_episodes(spread) -> None:
    # Same reset seeds and the same expert seed: the centralized view replays generate().
    team = spread.generate(2, seed=4, deterministic=True)
    view = spread.centralized
    joint = rollouts(view, view.load_expert(policy_seed(4)), 2, seed=4, deterministic=True)
    for episode, trajectory in zip(joint_episodes(team), joint, strict=True):
        rebuilt, marked = split_joint_trajectory(trajectory, spread.agents, 5)
        np.testing.assert_array_equal(rebuilt.observations, episode.observations)
        np.testing.assert_array_equal(rebuilt.actions, episode.actions)
        np.testing.assert_allclose(rebuilt.rewards.sum(), episode.team_return)
        assert marked == [0, 1, 2]
    assert team.aligned_episode_seeds()[::3] == episode_seeds(4, 2)
    assert len(generate(view, 1, seed=0).trajectories[0].acts) == spread.horizon


def test_joint_trajectory_round_trip_keeps_the_marked_agents(clean) -> None:
    episode = joint_episodes(clean)[0]
    trajectory = joint_trajectory(episode, 5, corrupted_agents=[2])
    assert trajectory.obs.shape == (26, 63)
    np.testing.assert_array_equal(trajectory.obs[:, 18:21], np.tile([1, 0, 0], (26, 1)))
    rebuilt, marked = split_joint_trajectory(trajectory, episode.agents, 5)
    np.testing.assert_array_equal(rebuilt.observations, episode.observations)
    np.testing.assert_array_equal(rebuilt.actions, episode.actions)
    # The centralized view keeps only the team reward: equal shares.
    np.testing.assert_allclose(rebuilt.rewards, np.tile(episode.rewards.sum(axis=0) / 3, (3, 1)))
    assert marked == [2]
