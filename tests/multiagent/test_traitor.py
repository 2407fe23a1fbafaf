from __future__ import annotations

import re

import numpy as np
import pytest

from harness import plugins
from harness.demos import generate
from harness.multiagent.sharing import TeamLayout, joint_episodes
from harness.options import OptionError


@pytest.mark.parametrize("replace", [False, True])
def test_traitor_labels_exactly_one_agent_per_corrupted_demonstration(
    spread, clean, replace
) -> None:
    result = plugins.make_corruption("traitor").apply(clean, spread, 3, seed=0, replace=replace)
    record = result.corruptions[-1]
    groups = TeamLayout.of(result).groups()
    assert len(groups) == (4 if replace else 7) and len(record.episodes) == 3
    for e, group in enumerate(groups):
        expected = 1 if e in record.episodes else 0
        assert result.corrupted[group].sum() == expected
    assert list(record.indices) == np.flatnonzero(result.corrupted).tolist()
    for i in record.indices:
        assert result.sources[i] == "traitor"
    # The traitor's teammates are clean expert trajectories of the same (real) episode.
    for e in record.episodes:
        assert [result.sources[i] for i in groups[e]].count("expert") == 2


def test_only_the_traitor_plays_the_adversary(spread, clean) -> None:
    result = plugins.make_corruption("traitor", {"agent": 1}).apply(clean, spread, 6, seed=4)
    adversary, expert = spread.load_adversary(0), spread.load_expert(0)
    episodes = result.corruptions[-1].episodes
    assert result.corrupted[[3 * e + 1 for e in episodes]].all()

    def agreement(policy, agent: int) -> float:
        # Share of the (sampled) actions that are the policy's greedy choice.
        trajectories = [result.trajectories[3 * e + agent] for e in episodes]
        obs = np.concatenate([t.obs[:-1] for t in trajectories])
        acts = np.concatenate([t.acts for t in trajectories])
        return float(np.mean(policy.predict(obs, deterministic=True)[0] == acts))

    assert agreement(adversary, 1) > 0.8 and agreement(expert, 1) < 0.3
    for teammate in (0, 2):
        assert agreement(expert, teammate) > 0.7 and agreement(adversary, teammate) < 0.4


def test_traitor_demonstrations_score_below_expert_ones(spread) -> None:
    clean = spread.generate(10, seed=1)
    result = plugins.make_corruption("traitor").apply(clean, spread, 10, seed=1)
    episodes = joint_episodes(result)
    expert = np.mean([e.team_return for e in episodes[:10]])
    betrayed = np.mean([e.team_return for e in episodes[10:]])
    assert expert - betrayed > 10


def test_random_traitor_plays_uniform_actions(spread, clean) -> None:
    result = plugins.make_corruption("traitor", {"policy": "random", "agent": 2}).apply(
        clean, spread, 4, seed=0
    )
    actions = np.concatenate([result.trajectories[3 * e + 2].acts for e in range(4, 8)])
    assert np.bincount(actions, minlength=5).min() > 5
    assert result.corruptions[-1].options == {"policy": "random", "agent": 2}


def test_traitor_is_deterministic(spread, clean) -> None:
    first = plugins.make_corruption("traitor").apply(clean, spread, 2, seed=6)
    second = plugins.make_corruption("traitor").apply(clean, spread, 2, seed=6)
    for a, b in zip(first.trajectories, second.trajectories, strict=True):
        np.testing.assert_array_equal(a.acts, b.acts)
    np.testing.assert_array_equal(first.corrupted, second.corrupted)


def test_traitor_needs_a_multi_agent_environment() -> None:
    grid = plugins.get_env("gridworld")
    demos = generate(grid, 2, seed=0)
    message = (
        "Corruption 'traitor' needs a multi-agent environment (kind 'pettingzoo'); "
        "'gridworld' is of kind 'gymnasium'."
    )
    with pytest.raises(ValueError, match=re.escape(message)):
        plugins.make_corruption("traitor").apply(demos, grid, 1, seed=0)


def test_traitor_agent_must_exist(spread, clean) -> None:
    with pytest.raises(
        OptionError,
        match=re.escape("traitor option 'agent' is 3, but 'simple-spread' has agents 0..2."),
    ):
        plugins.make_corruption("traitor", {"agent": "3"}).apply(clean, spread, 1, seed=0)
    with pytest.raises(OptionError, match=re.escape("must be a non-negative index, got -1")):
        plugins.make_corruption("traitor", {"agent": "-1"})
