"""The RM-ENT paper's 5x5 grid world, and its exact optimal policy.

The agent starts in the lower-left cell and must reach the upper-right cell.
Cells are numbered ``row * 5 + col`` with row 0 at the top, so the start is
cell 20 and the goal cell 4. Actions: 0 up, 1 right, 2 down, 3 left; a move
into the wall leaves the agent in place. Every step costs -1 and reaching the
goal ends the episode, so the return is minus the number of steps taken.

Importing this module registers the environment with Gymnasium as
``harness/GridWorld-v0``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from harness.policy import Policy

if TYPE_CHECKING:  # imitation imports torch; keep this module light.
    from imitation.data.types import TrajectoryWithRew

SIZE = 5
N_STATES = SIZE * SIZE
N_ACTIONS = 4
START = (SIZE - 1) * SIZE  # lower-left
GOAL = SIZE - 1  # upper-right
GYM_ID = "harness/GridWorld-v0"
# (row, col) change of each action: up, right, down, left.
MOVES = np.array([(-1, 0), (0, 1), (1, 0), (0, -1)])


def step_state(state: int, action: int) -> int:
    """Return the cell reached from ``state`` by ``action`` (walls block)."""
    row, col = divmod(int(state), SIZE)
    d_row, d_col = MOVES[int(action)]
    row = min(max(row + d_row, 0), SIZE - 1)
    col = min(max(col + d_col, 0), SIZE - 1)
    return row * SIZE + col


def optimal_q_values(gamma: float = 1.0) -> np.ndarray:
    """Return the optimal action values ``(N_STATES, N_ACTIONS)`` by value iteration."""
    next_state = np.array([[step_state(s, a) for a in range(N_ACTIONS)] for s in range(N_STATES)])
    value = np.zeros(N_STATES)
    for _ in range(10 * N_STATES):
        q = -1.0 + gamma * value[next_state]
        q[GOAL] = 0.0
        new_value = q.max(axis=1)
        if np.allclose(new_value, value):
            break
        value = new_value
    return q


def optimal_actions() -> np.ndarray:
    """Return a ``(N_STATES, N_ACTIONS)`` mask of the optimal actions of each cell."""
    q = optimal_q_values()
    return np.isclose(q, q.max(axis=1, keepdims=True))


class GridWorldEnv(gym.Env):
    """The 5x5 grid world; observations are cell indices."""

    metadata = {"render_modes": ["ansi"]}

    def __init__(self, render_mode: str | None = None) -> None:
        self.observation_space = gym.spaces.Discrete(N_STATES)
        self.action_space = gym.spaces.Discrete(N_ACTIONS)
        self.render_mode = render_mode
        self._state = START

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Put the agent on the start cell."""
        super().reset(seed=seed)
        self._state = START
        return self._state, {}

    def step(self, action: int):
        """Move, paying -1; the episode terminates on the goal."""
        if not self.action_space.contains(action):
            raise ValueError(f"Invalid grid-world action {action!r}; expected 0..3.")
        self._state = step_state(self._state, action)
        return self._state, -1.0, self._state == GOAL, False, {}

    def render(self) -> str:
        """Draw the grid with the agent as A and the goal as G."""
        cells = ["A" if i == self._state else "G" if i == GOAL else "." for i in range(N_STATES)]
        return "\n".join("".join(cells[r * SIZE : (r + 1) * SIZE]) for r in range(SIZE))


class GridExpert(Policy):
    """The optimal grid-world policy: uniform over the optimal actions, or the first when greedy.

    Args:
        seed: Seed of the sampling among optimal actions.

    """

    def __init__(self, seed: int = 0) -> None:
        super().__init__(seed=seed)
        self._optimal = optimal_actions()

    def _masks(self, observations: np.ndarray) -> np.ndarray:
        return self._optimal[np.asarray(observations).reshape(-1).astype(np.int64)]

    def action_probabilities(self, observations: np.ndarray) -> np.ndarray:
        """Return the uniform distribution over each cell's optimal actions, ``(N, 4)``."""
        masks = self._masks(observations).astype(np.float64)
        return masks / masks.sum(axis=1, keepdims=True)

    def sample(self, observations: np.ndarray) -> np.ndarray:
        """Return an optimal action per cell, uniformly among its optimal ones."""
        masks = self._masks(observations)
        # The largest of one uniform draw per optimal action: kept for the
        # datasets it has generated (inverse-CDF sampling draws differently).
        return (self.rng.random(masks.shape) * masks).argmax(axis=1)


def trajectory(actions: Sequence[int]) -> TrajectoryWithRew:
    """Return the trajectory ``actions`` make from the start cell (walls block, -1 a step)."""
    from imitation.data.types import TrajectoryWithRew

    cells = [START]
    for action in actions:
        cells.append(step_state(cells[-1], action))
    return TrajectoryWithRew(
        obs=np.array(cells),
        acts=np.array(actions),
        infos=None,
        terminal=cells[-1] == GOAL,
        rews=-np.ones(len(actions)),
    )


def random_walk(rng: np.random.Generator, steps: int = 25) -> TrajectoryWithRew:
    """Return uniformly random moves from the start for ``steps`` steps, or until the goal."""
    actions: list[int] = []
    cell = START
    for _ in range(steps):
        action = int(rng.integers(N_ACTIONS))
        actions.append(action)
        cell = step_state(cell, action)
        if cell == GOAL:
            break
    return trajectory(actions)


def paper_paths() -> dict[str, TrajectoryWithRew]:
    """Return the demonstration kinds of the paper's Fig. 1, built by hand.

    ``correct_1`` runs along the bottom row and up the right column,
    ``correct_2`` up the left column and along the top row (two different
    optimal 8-step paths); ``adversarial`` runs to the bottom-right corner and
    back, never approaching the goal.
    """
    up, right, left = 0, 1, 3
    return {
        "correct_1": trajectory([right] * 4 + [up] * 4),
        "correct_2": trajectory([up] * 4 + [right] * 4),
        "adversarial": trajectory([right] * 4 + [left] * 4),
    }


def greedy_accuracy(policy: Any) -> float:
    """Return the share of the 24 non-goal cells where ``policy``'s greedy action is optimal."""
    cells = np.array([cell for cell in range(N_STATES) if cell != GOAL])
    actions, _ = policy.predict(cells, deterministic=True)
    return float(optimal_actions()[cells, np.asarray(actions)].mean())


def load_expert(spec: Any, seed: int) -> GridExpert:
    """Expert factory of the ``gridworld`` entry."""
    return GridExpert(seed)


gym.register(GYM_ID, entry_point=GridWorldEnv, max_episode_steps=25)
