"""Sampling demonstrations from a policy, reproducibly and replayably.

Episode ``i`` of ``n`` sampled with ``seed`` starts from
``env.reset(seed=episode_seeds(seed, n)[i])``; every environment here is a
deterministic function of its reset seed and the actions, so each trajectory
can be replayed (:func:`replay`) from its seed and actions alone. The seeds are
drawn sequentially, so the first ``k`` episodes of ``n`` are the same for every
``n >= k``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np

from harness.dataset import Demonstrations
from harness.policy import Policy
from harness.seeding import episode_seeds, policy_seed

if TYPE_CHECKING:
    from imitation.data.types import TrajectoryWithRew

    from harness.envs.spec import EnvSpec


def _episode(
    env: gym.Env, policy: Policy, reset_seed: int, deterministic: bool, max_steps: int | None = None
) -> TrajectoryWithRew:
    from imitation.data.types import TrajectoryWithRew

    obs, _ = env.reset(seed=reset_seed)
    observations, actions, rewards = [obs], [], []
    state, episode_start = None, np.ones(1, dtype=bool)
    terminated = truncated = False
    while not (terminated or truncated) and (max_steps is None or len(actions) < max_steps):
        action, state = policy.predict(
            np.asarray(obs)[None],
            state=state,
            episode_start=episode_start,
            deterministic=deterministic,
        )
        episode_start = np.zeros(1, dtype=bool)
        action = np.asarray(action)[0]
        obs, reward, terminated, truncated, _ = env.step(action)
        observations.append(obs)
        actions.append(action)
        rewards.append(reward)
    return TrajectoryWithRew(
        obs=np.asarray(observations),
        acts=np.asarray(actions),
        infos=None,
        terminal=bool(terminated),
        rews=np.asarray(rewards, dtype=np.float64),
    )


def rollouts(
    spec: EnvSpec, policy: Policy, n: int, *, seed: int, deterministic: bool = False
) -> list[TrajectoryWithRew]:
    """Run ``policy`` for ``n`` episodes of ``spec``'s environment.

    Works for any spec whose ``make_env`` returns an environment with the
    Gymnasium API, and any policy with the stable-baselines3 ``predict``
    convention. The policy's own randomness is its business (seed it).

    Args:
        spec: The environment.
        policy: The policy, called on batches of one observation.
        n: Number of episodes.
        seed: Seed of the episodes' reset seeds (see :func:`episode_seeds`).
        deterministic: Passed to ``predict``: greedy actions when true.

    Returns:
        One trajectory per episode, in order.

    """
    env = spec.make_env()
    try:
        return [_episode(env, policy, s, deterministic) for s in episode_seeds(seed, n)]
    finally:
        env.close()


def generate(
    spec: EnvSpec, n: int, *, seed: int, deterministic: bool | None = None
) -> Demonstrations:
    """Sample ``n`` expert demonstrations of ``spec``, reproducibly.

    How is the environment's business (:meth:`harness.envs.spec.EnvSpec.generate`:
    :func:`expert_demonstrations` by default, joint episodes for a multi-agent spec).

    Args:
        spec: The environment.
        n: Number of demonstrations.
        seed: Seed of everything random: the expert's sampling and the resets.
        deterministic: Greedy expert actions instead of sampled ones; ``None``
            leaves it to the environment (``spec.greedy_demonstrations``).

    """
    return spec.generate(n, seed=seed, deterministic=deterministic)


def expert_demonstrations(
    spec: EnvSpec, n: int, *, seed: int, deterministic: bool = False
) -> Demonstrations:
    """Roll out ``n`` episodes of ``spec``'s expert in ``spec.make_env()``.

    The expert is ``spec.load_expert(policy_seed(seed))``; actions are sampled
    from its stochastic policy unless ``deterministic``. ``info`` records the
    episodes' reset seeds as ``episode_seeds``.
    """
    if n < 1:
        raise ValueError(f"Need at least one demonstration, got n={n}.")
    expert = spec.load_expert(policy_seed(seed))
    trajectories = rollouts(spec, expert, n, seed=seed, deterministic=deterministic)
    return Demonstrations(
        tuple(trajectories),
        np.zeros(n, dtype=bool),
        spec.name,
        seed,
        ("expert",) * n,
        {"policy": "expert", "deterministic": deterministic},
        episode_seeds=tuple(episode_seeds(seed, n)),
    )


class _Scripted(Policy):
    """A policy that plays a fixed action sequence, one action per call."""

    def __init__(self, actions: np.ndarray) -> None:
        super().__init__()
        self._actions = iter(np.asarray(actions))

    def sample(self, observations: np.ndarray) -> np.ndarray:
        return np.asarray([next(self._actions)])

    greedy = sample


def replay(spec: EnvSpec, actions: np.ndarray, reset_seed: int) -> TrajectoryWithRew:
    """Replay ``actions`` from ``env.reset(seed=reset_seed)`` and return the trajectory.

    Stops when the episode ends or the actions run out, whichever is first.
    """
    env = spec.make_env()
    try:
        return _episode(env, _Scripted(actions), reset_seed, True, max_steps=len(actions))
    finally:
        env.close()
