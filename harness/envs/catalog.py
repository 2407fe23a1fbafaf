"""The built-in benchmark environments, registered through this package's entry points.

Horizons are Gymnasium's own time limits. Feature maps are the defaults for
linear learners: one-hot cells for the grid, RBFs for MountainCar's two state
dimensions, random Fourier features for the higher-dimensional states.
"""

from __future__ import annotations

from harness.envs import gridworld
from harness.envs.spec import EnvSpec
from harness.features import FourierFeatures, OneHotFeatures, RBFFeatures

#: Expert factory of the environments with a trained RL expert.
_TRAINED_EXPERT = "harness.envs.experts:load_expert"

GRIDWORLD = EnvSpec(
    name="gridworld",
    gym_id=f"harness.envs.gridworld:{gridworld.GYM_ID}",
    horizon=25,
    description="The RM-ENT paper's 5x5 grid world: lower-left start, upper-right goal, 4 moves.",
    expert="harness.envs.gridworld:load_expert",
    features=OneHotFeatures(gridworld.N_STATES),
    episode_end="success",
)

CARTPOLE = EnvSpec(
    name="cartpole",
    gym_id="CartPole-v1",
    horizon=500,
    description="Balance a pole on a cart; +1 per step, the episode ends when the pole falls.",
    expert=_TRAINED_EXPERT,
    features=FourierFeatures(),
    episode_end="failure",
)

MOUNTAINCAR = EnvSpec(
    name="mountaincar",
    gym_id="MountainCar-v0",
    horizon=200,
    description="Drive an underpowered car up a hill; -1 per step until the flag is reached.",
    expert=_TRAINED_EXPERT,
    features=RBFFeatures(),
    episode_end="success",
)

ACROBOT = EnvSpec(
    name="acrobot",
    gym_id="Acrobot-v1",
    horizon=500,
    description="Swing a two-link arm's tip above a line; -1 per step until it is.",
    expert=_TRAINED_EXPERT,
    features=FourierFeatures(),
    episode_end="success",
)

LUNARLANDER = EnvSpec(
    name="lunarlander",
    gym_id="LunarLander-v2",
    horizon=1000,
    description="Land a Box2D lander on the pad with 4 discrete engine actions.",
    expert=_TRAINED_EXPERT,
    features=FourierFeatures(),
    episode_end="success",
)

#: Every built-in environment, in ``harness list`` order.
BUILTIN = (GRIDWORLD, CARTPOLE, MOUNTAINCAR, ACROBOT, LUNARLANDER)
