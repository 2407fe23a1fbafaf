"""Fixed-horizon variants of the classic-control tasks, built from ``seals``.

An episode that ends when the goal is reached tells an imitation learner what
the task rewards: a learned reward that makes every step cost is maximized by
ending sooner, whatever the demonstrations show (the termination bias of
Kostrikov et al. 2019, "Discriminator-Actor-Critic"). The ``seals`` package of
the imitation library's authors removes it by making every episode last the
full horizon. What its variants change, read from seals 0.2.1:

* ``seals/MountainCar-v0`` (``seals.classic_control.mountain_car``): Gymnasium's
  ``MountainCar-v0`` (same dynamics, same initial states: position uniform in
  [-0.6, -0.4], velocity 0; same -1 reward per step) with observations cast to
  float32 (already their dtype) and :class:`seals.util.AbsorbAfterDoneWrapper`:
  once the flag is reached the last observation repeats with reward 0 and the
  actions are ignored until step 200. Returns are therefore the original ones.
* ``seals/CartPole-v0`` (``seals.classic_control.FixedHorizonCartPole``):
  Gymnasium's CartPole dynamics and initial states (every state uniform in
  [-0.05, 0.05]) that never terminate: the reward is 1 while the cart is
  within 2.4 of the centre and the pole within 12 degrees of upright, else 0,
  and the simulation goes on after a fall. The pole angle is wrapped to
  [-pi, pi] and the observation space's bounds are widened to match (cart
  position and the velocities unbounded). Episodes last 500 steps.

Acrobot has no ``seals`` variant; :data:`ACROBOT_ID` is Gymnasium's
``Acrobot-v1`` inside the same absorbing wrapper, the construction seals uses
for MountainCar: after the tip crosses the line the last observation repeats
with reward 0 until step 500, so returns are the original ones too.

Importing this module registers :data:`ACROBOT_ID` with Gymnasium; the seals
ids are registered by ``import seals``, which their specs' ``"seals:<id>"``
gym ids trigger only when an environment is built.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

#: Gymnasium id of the fixed-horizon Acrobot.
ACROBOT_ID = "harness/FixedHorizonAcrobot-v1"
#: Its horizon: ``Acrobot-v1``'s own time limit.
ACROBOT_HORIZON = 500


def acrobot(**kwargs: Any) -> gym.Env:
    """Build ``Acrobot-v1`` with seals' absorbing state after the goal.

    Args:
        **kwargs: Keyword arguments of ``gymnasium.make`` for ``Acrobot-v1``
            (``render_mode`` among them).

    """
    from seals.util import AbsorbAfterDoneWrapper

    return AbsorbAfterDoneWrapper(gym.make("Acrobot-v1", **kwargs))


gym.register(ACROBOT_ID, entry_point=acrobot, max_episode_steps=ACROBOT_HORIZON)
