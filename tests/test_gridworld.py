"""The paper's grid world and its optimal policy."""

from __future__ import annotations

import numpy as np

from harness import plugins
from harness.envs import gridworld


def test_optimal_actions_move_up_or_right_everywhere_but_the_goal() -> None:
    optimal = gridworld.optimal_actions()
    for cell in range(gridworld.N_STATES):
        row, col = divmod(cell, gridworld.SIZE)
        if cell == gridworld.GOAL:
            continue
        expected = {a for a, ok in ((0, row > 0), (1, col < gridworld.SIZE - 1)) if ok}
        assert set(np.flatnonzero(optimal[cell])) == expected, cell


def test_start_value_is_eight_steps() -> None:
    assert gridworld.optimal_q_values()[gridworld.START].max() == -8.0


def test_walls_block_and_goal_terminates() -> None:
    env = plugins.get_env("gridworld").make_env()
    obs, _ = env.reset(seed=0)
    assert obs == gridworld.START
    obs, reward, terminated, truncated, _ = env.step(3)  # left into the wall
    assert (obs, reward, terminated, truncated) == (gridworld.START, -1.0, False, False)
    for action in [0, 0, 0, 0, 1, 1, 1]:
        obs, *_ = env.step(action)
    obs, reward, terminated, _, _ = env.step(1)
    assert (obs, reward, terminated) == (gridworld.GOAL, -1.0, True)


def test_expert_reaches_goal_in_eight_steps_sampled_or_greedy() -> None:
    spec = plugins.get_env("gridworld")
    for deterministic in (True, False):
        expert = spec.load_expert(seed=3)
        env = spec.make_env()
        obs, _ = env.reset(seed=0)
        steps, done = 0, False
        while not done:
            action = expert.predict(np.array([obs]), deterministic=deterministic)[0][0]
            obs, _, terminated, truncated, _ = env.step(int(action))
            steps, done = steps + 1, terminated or truncated
        assert (steps, obs) == (8, gridworld.GOAL)
