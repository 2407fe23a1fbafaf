"""The built-in benchmark environments, registered through this package's entry points.

Horizons are Gymnasium's own time limits. Feature maps are the defaults for
linear learners: one-hot cells for the grid, RBFs for MountainCar's two state
dimensions, random Fourier features for the higher-dimensional states.

The ``seals-`` entries are fixed-horizon twins of CartPole, MountainCar and
Acrobot (:mod:`harness.envs.fixed_horizon` says what they change): every
episode lasts the horizon, so ending early leaks nothing to a learner. They
keep their twin's feature map and reuse its trained expert
(:data:`harness.envs.experts.SHARED_EXPERTS`): spaces, dynamics and initial
states are the twin's.
"""

from __future__ import annotations

from harness.envs import fixed_horizon, gridworld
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

SEALS_CARTPOLE = EnvSpec(
    name="seals-cartpole",
    gym_id="seals:seals/CartPole-v0",
    horizon=500,
    description="CartPole that never ends: +1 per step while upright and on track, else 0.",
    expert=_TRAINED_EXPERT,
    features=FourierFeatures(),
    episode_end="horizon",
)

SEALS_MOUNTAINCAR = EnvSpec(
    name="seals-mountaincar",
    gym_id="seals:seals/MountainCar-v0",
    horizon=200,
    description="MountainCar of fixed length: -1 per step, then reward 0 at the flag until 200.",
    expert=_TRAINED_EXPERT,
    features=RBFFeatures(),
    episode_end="horizon",
)

SEALS_ACROBOT = EnvSpec(
    name="seals-acrobot",
    gym_id=f"harness.envs.fixed_horizon:{fixed_horizon.ACROBOT_ID}",
    horizon=fixed_horizon.ACROBOT_HORIZON,
    description="Acrobot of fixed length: -1 per step, then reward 0 above the line until 500.",
    expert=_TRAINED_EXPERT,
    features=FourierFeatures(),
    episode_end="horizon",
)

#: Every built-in environment, in ``harness list`` order.
BUILTIN = (
    GRIDWORLD,
    CARTPOLE,
    MOUNTAINCAR,
    ACROBOT,
    LUNARLANDER,
    SEALS_CARTPOLE,
    SEALS_MOUNTAINCAR,
    SEALS_ACROBOT,
)

# Box-action environments (issue 15). Their experts are SAC agents with a
# squashed Gaussian policy; their feature maps follow the discrete versions'
# reasoning: RBFs for MountainCar's two state dimensions, random Fourier
# features for Pendulum's (cos, sin, velocity), the lander's eight and the
# hopper's eleven (MuJoCo joint positions and velocities).

PENDULUM = EnvSpec(
    name="pendulum",
    gym_id="Pendulum-v1",
    horizon=200,
    description="Swing a pendulum up and hold it with a torque in [-2, 2]; fixed 200 steps.",
    expert=_TRAINED_EXPERT,
    features=FourierFeatures(),
    episode_end="horizon",
)

MOUNTAINCAR_CONTINUOUS = EnvSpec(
    name="mountaincar-continuous",
    gym_id="MountainCarContinuous-v0",
    horizon=999,
    description="Drive the underpowered car up the hill with a force in [-1, 1]; +100 at the flag.",
    expert=_TRAINED_EXPERT,
    features=RBFFeatures(),
    episode_end="success",
)

LUNARLANDER_CONTINUOUS = EnvSpec(
    name="lunarlander-continuous",
    gym_id="LunarLander-v2",
    horizon=1000,
    description="Land the Box2D lander on the pad with two continuous engine throttles.",
    expert=_TRAINED_EXPERT,
    features=FourierFeatures(),
    episode_end="success",
    make_kwargs={"continuous": True},
    # Its PPO expert keeps a wide Gaussian (the zoo's entropy bonus): sampled,
    # it scores 136.5 over 100 episodes against 246.4 greedy, about 0.75
    # normalized, so its demonstrations are its greedy actions.
    greedy_demonstrations=True,
)

HOPPER = EnvSpec(
    name="hopper",
    gym_id="Hopper-v4",
    horizon=1000,
    description="Hop forward on a MuJoCo leg with three joint torques in [-1, 1]; ends on a fall.",
    expert=_TRAINED_EXPERT,
    features=FourierFeatures(),
    episode_end="failure",
)

#: The Box-action environments, in ``harness list`` order after :data:`BUILTIN`.
CONTINUOUS = (PENDULUM, MOUNTAINCAR_CONTINUOUS, LUNARLANDER_CONTINUOUS, HOPPER)
