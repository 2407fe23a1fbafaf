from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
from imitation.data.types import Trajectory

from harness import plugins
from harness.learners.transitions import demo_transitions, require_supported_spaces
from harness.task import Task


def _traj(n: int, start: int = 0) -> Trajectory:
    return Trajectory(
        obs=np.arange(start, start + n + 1, dtype=np.float32)[:, None],
        acts=np.arange(n) % 2,
        infos=None,
        terminal=True,
    )


def _task(obs_space=None, act_space=None) -> Task:
    return Task(
        env="toy",
        observation_space=obs_space or gym.spaces.Box(-100, 100, (1,)),
        action_space=act_space or gym.spaces.Discrete(2),
        horizon=10,
        features=None,
        env_step_budget=0,
        make_env=lambda: None,
    )


def test_pools_all_pairs_without_the_final_observation():
    obs, acts = demo_transitions(
        [_traj(3), _traj(2, 10)], _task(), subsample=1, rng=np.random.default_rng(0)
    )
    np.testing.assert_array_equal(obs[:, 0], [0, 1, 2, 10, 11])
    np.testing.assert_array_equal(acts, [0, 1, 0, 0, 1])


def test_subsampling_keeps_every_kth_pair_from_a_random_offset():
    rng = np.random.default_rng(4)
    offset = int(np.random.default_rng(4).integers(5))
    obs, _ = demo_transitions([_traj(20)], _task(), subsample=5, rng=rng)
    np.testing.assert_array_equal(obs[:, 0], np.arange(offset, 20, 5))


def test_an_action_outside_the_space_names_the_demonstration():
    bad = Trajectory(obs=np.zeros((3, 1)), acts=np.array([1, 2]), infos=None, terminal=True)
    with pytest.raises(
        ValueError, match=re.escape("demonstration 1: acts[1] = 2 is not an action")
    ):
        demo_transitions([_traj(2), bad], _task(), subsample=1, rng=np.random.default_rng(0))


def test_subsample_must_be_positive():
    with pytest.raises(ValueError, match=re.escape("subsample must be >= 1, got 0")):
        demo_transitions([_traj(2)], _task(), subsample=0, rng=np.random.default_rng(0))


def test_continuous_actions_are_rejected_with_the_task_name():
    task = _task(act_space=gym.spaces.Box(-1, 1, (2,)))
    with pytest.raises(ValueError, match=re.escape("BC needs a Discrete action space")):
        require_supported_spaces(task, "BC")


def test_builtin_tasks_are_supported():
    assert require_supported_spaces(plugins.get_env("gridworld").task(), "BC") == 4
    assert require_supported_spaces(plugins.get_env("acrobot").task(), "FEM") == 3
