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

if TYPE_CHECKING:
    from imitation.data.types import TrajectoryWithRew

    from harness.envs.spec import EnvSpec
    from harness.learner import Policy


def episode_seeds(seed: int, n: int) -> list[int]:
    """Return the reset seeds of the ``n`` episodes sampled with ``seed``."""
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[1])
    return [int(s) for s in rng.integers(0, 2**31, size=n)]


def policy_seed(seed: int) -> int:
    """Return the seed handed to the expert factory when sampling with ``seed``."""
    return int(np.random.SeedSequence(seed).spawn(2)[0].generate_state(1)[0])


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


def generate(spec: EnvSpec, n: int, *, seed: int, deterministic: bool = False) -> Demonstrations:
    """Sample ``n`` expert demonstrations of ``spec``, reproducibly.

    The expert is ``spec.load_expert(policy_seed(seed))``; actions are sampled
    from its stochastic policy unless ``deterministic``. ``info`` records the
    episodes' reset seeds under ``"episode_seeds"``. Specs of another ``kind``
    (multi-agent) provide their own ``generate`` method, which this calls.

    Args:
        spec: The environment.
        n: Number of demonstrations.
        seed: Seed of everything random: the expert's sampling and the resets.
        deterministic: Greedy expert actions instead of sampled ones.

    """
    if spec.kind != "gymnasium":
        # Multi-agent specs sample joint episodes themselves, seeded the same way.
        return spec.generate(n, seed=seed, deterministic=deterministic)
    if n < 1:
        raise ValueError(f"Need at least one demonstration, got n={n}.")
    expert = spec.load_expert(policy_seed(seed))
    trajectories = rollouts(spec, expert, n, seed=seed, deterministic=deterministic)
    info = {
        "policy": "expert",
        "deterministic": deterministic,
        "episode_seeds": episode_seeds(seed, n),
    }
    return Demonstrations(
        tuple(trajectories), np.zeros(n, dtype=bool), spec.name, seed, ("expert",) * n, info
    )


class _Scripted:
    """A policy that plays a fixed action sequence."""

    def __init__(self, actions: np.ndarray) -> None:
        self._actions = iter(np.asarray(actions))

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        return np.asarray([next(self._actions)]), state


def replay(spec: EnvSpec, actions: np.ndarray, reset_seed: int) -> TrajectoryWithRew:
    """Replay ``actions`` from ``env.reset(seed=reset_seed)`` and return the trajectory.

    Stops when the episode ends or the actions run out, whichever is first.
    """
    env = spec.make_env()
    try:
        return _episode(env, _Scripted(actions), reset_seed, True, max_steps=len(actions))
    finally:
        env.close()
