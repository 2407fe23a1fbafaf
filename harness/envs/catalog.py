"""The built-in benchmark environments, registered through this package's entry points."""

from __future__ import annotations

from harness.envs import gridworld
from harness.envs.spec import EnvSpec
from harness.features import OneHotFeatures

GRIDWORLD = EnvSpec(
    name="gridworld",
    gym_id=f"harness.envs.gridworld:{gridworld.GYM_ID}",
    horizon=25,
    description="The RM-ENT paper's 5x5 grid world: lower-left start, upper-right goal, 4 moves.",
    expert="harness.envs.gridworld:load_expert",
    features=OneHotFeatures(gridworld.N_STATES),
    episode_end="success",
)
