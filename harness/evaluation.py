"""Evaluating a policy's return in a registered environment."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from harness.envs.spec import EnvSpec
    from harness.policy import Policy


@dataclass(frozen=True)
class Evaluation:
    """Episode returns of one policy.

    Attributes:
        returns: Undiscounted return of each episode, shape ``(episodes,)``.
        lengths: Length of each episode, shape ``(episodes,)``.
        normalized: ``(mean - R_random) / (R_expert - R_random)``, or ``None``
            when the environment has no reference returns yet.

    """

    returns: np.ndarray
    lengths: np.ndarray
    normalized: float | None

    @property
    def mean(self) -> float:
        """Mean episode return."""
        return float(np.mean(self.returns))


def evaluate(
    policy: Policy, spec: EnvSpec, *, episodes: int, seed: int, deterministic: bool = True
) -> Evaluation:
    """Return the returns of ``policy`` over ``episodes`` episodes of ``spec``.

    The same policy and seed give the same returns; actions are greedy unless
    ``deterministic`` is false. How an environment runs a policy is its own
    business (:meth:`harness.envs.spec.EnvSpec.evaluate`: one agent by default,
    the whole team for a multi-agent spec).
    """
    return spec.evaluate(policy, episodes=episodes, seed=seed, deterministic=deterministic)


def evaluate_single_agent(
    policy: Policy, spec: EnvSpec, *, episodes: int, seed: int, deterministic: bool = True
) -> Evaluation:
    """Run ``policy`` for ``episodes`` consecutive episodes of ``spec.make_env()``.

    The environment is reset with ``seed`` once; each later episode starts
    from an unseeded reset. The episodes, returns and lengths are those of
    stable-baselines3's ``evaluate_policy`` on a seeded one-environment
    ``DummyVecEnv`` with a ``Monitor`` (returns rounded to 6 decimals, as
    ``Monitor`` does; ``tests/test_evaluation.py`` checks the two agree), so
    rows stored before this loop replaced that one stay reproducible. The
    policy gets what the vectorized environment would give it: a batch of one
    observation cast to the observation space's dtype, the recurrent state it
    returned last and whether the episode just started. Without the
    vectorized environment's per-step copies of observations and infos, 50
    episodes of an RM-ENT policy run 1.4-1.5 times faster (CPU time) on
    CartPole, MountainCar, LunarLander and Pendulum, 1.1 times on Hopper and
    1.9 times in the grid world (``benchmarks/evaluation_loop.py``).

    Raises:
        ValueError: ``policy.predict`` did not answer the batch of one
            observation with a batch of one action.
    """
    env = spec.make_env()
    returns, lengths = [], []
    state = None
    try:
        observation, _ = env.reset(seed=seed)
        while len(returns) < episodes:
            if returns:
                observation, _ = env.reset()
            rewards, state = _run_episode(env, policy, observation, state, deterministic)
            returns.append(round(sum(rewards), 6))
            lengths.append(len(rewards))
    finally:
        env.close()
    returns = np.asarray(returns, dtype=np.float64)
    reference = spec.reference
    normalized = None if reference is None else float(reference.normalize(float(returns.mean())))
    return Evaluation(returns, np.asarray(lengths, dtype=np.int64), normalized)


def _run_episode(
    env: Any, policy: Policy, observation: Any, state: Any, deterministic: bool
) -> tuple[list[float], Any]:
    """Step ``env`` from ``observation`` to the episode's end; return its rewards and the state."""
    space = env.observation_space
    rewards: list[float] = []
    done = False
    while not done:
        batch = np.empty((1, *space.shape), dtype=space.dtype)
        batch[0] = observation
        start = np.array([not rewards])
        actions, state = policy.predict(
            batch, state=state, episode_start=start, deterministic=deterministic
        )
        if np.ndim(actions) == 0 or len(actions) != 1:
            raise ValueError(
                f"{type(policy).__name__}.predict returned actions of shape "
                f"{np.shape(actions)} for a batch of one observation; expected "
                "(1, *action_shape)."
            )
        observation, reward, terminated, truncated, _ = env.step(actions[0])
        rewards.append(float(reward))
        done = bool(terminated or truncated)
    return rewards, state
