"""The random and structured-adversary demonstrations are real episodes of the environment."""

from __future__ import annotations

import numpy as np
import pytest

from harness import plugins
from harness.corruptions.adversary import StructuredAdversary
from harness.corruptions.policies import PermutedPolicy, UniformPolicy
from harness.demos import generate, replay
from harness.envs import gridworld
from harness.envs.spec import EnvSpec


@pytest.mark.parametrize("name", ["random", "structured-adversary"])
@pytest.mark.parametrize("replace", [False, True])
def test_trajectories_replay_from_their_recorded_seed(name, replace, grid, clean) -> None:
    out = plugins.make_corruption(name).apply(clean, grid, 3, seed=11, replace=replace)
    for i in np.flatnonzero(out.corrupted):
        trajectory = out.trajectories[i]
        replayed = replay(grid, trajectory.acts, out.aligned_episode_seeds()[i])
        np.testing.assert_array_equal(replayed.obs, trajectory.obs)
        np.testing.assert_array_equal(replayed.rews, trajectory.rews)
        assert replayed.terminal == trajectory.terminal


@pytest.mark.parametrize("name", ["random", "structured-adversary"])
def test_mountaincar_rollouts_replay_and_never_reach_the_flag(name, mountaincar) -> None:
    spec, clean = mountaincar
    out = plugins.make_corruption(name).apply(clean, spec, 2, seed=0)
    for i in (2, 3):
        trajectory = out.trajectories[i]
        replayed = replay(spec, trajectory.acts, out.aligned_episode_seeds()[i])
        np.testing.assert_array_equal(replayed.obs, trajectory.obs)
        # Neither the random policy nor the reversed expert climbs the hill.
        assert len(trajectory.acts) == spec.horizon and not trajectory.terminal


def test_grid_adversary_walks_to_the_upper_left_corner_and_never_reaches_the_goal(
    grid, clean
) -> None:
    greedy = StructuredAdversary({"deterministic": "true"}).apply(clean, grid, 2, seed=0)
    for trajectory in greedy.trajectories[4:]:
        # Up the left wall (cells 20, 15, 10, 5, 0), then pushing left until the horizon.
        assert trajectory.obs.tolist() == [20, 15, 10, 5] + [0] * 22
        assert trajectory.acts.tolist() == [0] * 4 + [3] * 21
    sampled = StructuredAdversary().apply(clean, grid, 4, seed=0)
    for trajectory in sampled.trajectories[4:]:
        assert gridworld.GOAL not in trajectory.obs
        assert len(trajectory.acts) == grid.horizon and not trajectory.terminal
        assert set(trajectory.obs.tolist()) <= {20, 15, 10, 5, 0}
        assert trajectory.obs[-1] == 0


def test_adversary_defaults_to_the_reversed_expert_elsewhere() -> None:
    # The grid world under another name has no entry in DEFAULT_PERMUTATIONS.
    other = EnvSpec(
        name="grid-copy",
        gym_id=f"harness.envs.gridworld:{gridworld.GYM_ID}",
        horizon=10,
        description="",
        expert="harness.envs.gridworld:load_expert",
    )
    clean = generate(other, 1, seed=0)
    out = StructuredAdversary().apply(clean, other, 2, seed=0)
    for trajectory in out.trajectories[1:]:
        # The expert moves up or right; reversed, it pushes down or left into the start corner.
        assert set(trajectory.acts.tolist()) <= {2, 3}
        assert trajectory.obs.tolist() == [gridworld.START] * 11


def test_adversary_custom_permutation(grid, clean) -> None:
    # Up <-> right swapped: the greedy expert's "up" becomes "right", along the bottom
    # row; in the right column its "up" becomes "right" again, into the wall.
    options = {"permutation": "[1, 0, 2, 3]", "deterministic": True}
    out = StructuredAdversary(options).apply(clean, grid, 1, seed=0)
    assert out.trajectories[4].obs.tolist() == [20, 21, 22, 23, 24] + [24] * 21


def test_random_rollouts_use_every_action(grid, clean) -> None:
    out = plugins.make_corruption("random").apply(clean, grid, 4, seed=0)
    actions = np.concatenate([t.acts for t in out.trajectories[4:]])
    assert set(actions.tolist()) == {0, 1, 2, 3}


def test_uniform_policy_batches_and_seeding() -> None:
    first, state = UniformPolicy(3, seed=4).predict(np.zeros((5, 2)), state="s")
    again, _ = UniformPolicy(3, seed=4).predict(np.zeros((5, 2)))
    assert first.shape == (5,) and state == "s"
    np.testing.assert_array_equal(first, again)
    assert UniformPolicy(3, seed=4).predict(np.asarray(7))[0].shape == (1,)


def test_permuted_policy_maps_the_wrapped_actions() -> None:
    class Fixed:
        def predict(self, observation, state=None, episode_start=None, deterministic=False):
            return np.asarray([0, 1, 2]) if deterministic else np.asarray([2, 2, 2]), state

    assert PermutedPolicy(Fixed(), [2, 0, 1]).predict(None)[0].tolist() == [1, 1, 1]
    assert PermutedPolicy(Fixed(), [2, 0, 1], greedy=True).predict(None)[0].tolist() == [2, 0, 1]
