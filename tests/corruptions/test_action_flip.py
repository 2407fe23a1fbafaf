from __future__ import annotations

import re

import numpy as np
import pytest
from imitation.data.types import TrajectoryWithRew

from harness import Demonstrations, plugins
from harness.corruptions.action_flip import ActionFlip
from harness.demos import generate, replay


def grid_demo(acts: list[int]) -> Demonstrations:
    """One hand-made grid-world demonstration (states are irrelevant to relabeling)."""
    trajectory = TrajectoryWithRew(
        obs=np.arange(len(acts) + 1),
        acts=np.asarray(acts),
        infos=None,
        terminal=False,
        rews=-np.ones(len(acts)),
    )
    return Demonstrations.clean([trajectory], "gridworld", seed=0)


def test_keeps_the_states_and_changes_every_action(grid, clean) -> None:
    out = ActionFlip().apply(clean, grid, 4, seed=3, replace=True)
    for before, after in zip(clean.trajectories, out.trajectories, strict=True):
        np.testing.assert_array_equal(after.obs, before.obs)
        np.testing.assert_array_equal(after.rews, before.rews)
        np.testing.assert_array_equal(after.acts, 3 - before.acts)
        assert np.all(after.acts != before.acts)
    assert out.corruptions[0].changed_fraction == (1.0,) * 4


def test_added_demonstrations_relabel_real_expert_episodes(grid, clean) -> None:
    out = ActionFlip().apply(clean, grid, 3, seed=5)
    for i in range(4, 7):
        flipped = out.trajectories[i]
        # Undo the flip and replay from the recorded seed: the expert's episode.
        expert = replay(grid, 3 - flipped.acts, out.aligned_episode_seeds()[i])
        np.testing.assert_array_equal(expert.obs, flipped.obs)
        assert expert.obs[-1] == 4  # the expert reached the goal
    assert not set(out.aligned_episode_seeds()[4:]) & set(clean.aligned_episode_seeds())


def test_custom_permutation() -> None:
    demos = grid_demo([0, 1, 2, 3, 0])
    spec = plugins.get_env("gridworld")
    out = ActionFlip({"permutation": "[1, 2, 3, 0]"}).apply(demos, spec, 1, seed=0, replace=True)
    np.testing.assert_array_equal(out.trajectories[0].acts, [1, 2, 3, 0, 1])


def test_fixed_points_keep_actions_and_are_measured() -> None:
    demos = grid_demo([0, 2, 0, 3])
    spec = plugins.get_env("gridworld")
    out = ActionFlip({"permutation": (0, 1, 3, 2)}).apply(demos, spec, 1, seed=0, replace=True)
    np.testing.assert_array_equal(out.trajectories[0].acts, [0, 3, 0, 2])
    assert out.corruptions[0].changed_fraction == (0.5,)


def test_a_demonstration_made_only_of_fixed_points_is_refused() -> None:
    demos = grid_demo([0, 1, 1])
    spec = plugins.get_env("gridworld")
    flip = ActionFlip({"permutation": (0, 1, 3, 2)})
    with pytest.raises(ValueError, match=re.escape("'action-flip' left trajectory 0 unchanged")):
        flip.apply(demos, spec, 1, seed=0, replace=True)


def test_a_permutation_must_list_every_action_once(grid, clean) -> None:
    flip = ActionFlip({"permutation": "[0, 0, 1, 2]"})
    with pytest.raises(ValueError, match=re.escape("must list each action 0..3 once")):
        flip.apply(clean, grid, 1, seed=0)
    with pytest.raises(ValueError, match=re.escape("got [1, 0]")):
        ActionFlip({"permutation": (1, 0)}).apply(clean, grid, 1, seed=0)


def test_mountaincar_keeps_no_push_the_middle_action(tmp_path) -> None:
    spec = plugins.get_env("mountaincar")
    clean = generate(spec, 2, seed=1)
    out = ActionFlip().apply(clean, spec, 2, seed=0, replace=True)
    for before, after, fraction in zip(
        clean.trajectories,
        out.trajectories,
        out.corruptions[0].changed_fraction,
        strict=True,
    ):
        np.testing.assert_array_equal(after.obs, before.obs)
        np.testing.assert_array_equal(after.acts, 2 - before.acts)  # left <-> right
        assert fraction == np.mean(before.acts != 1)
