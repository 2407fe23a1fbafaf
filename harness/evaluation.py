"""Evaluating a policy's return in a registered environment."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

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
    """Run ``policy`` in ``spec.make_env()`` with stable-baselines3's ``evaluate_policy``.

    The environment is reset with ``seed`` once, then runs ``episodes``
    consecutive episodes.
    """
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda: Monitor(spec.make_env())])
    venv.seed(seed)
    try:
        returns, lengths = evaluate_policy(
            policy,
            venv,
            n_eval_episodes=episodes,
            deterministic=deterministic,
            return_episode_rewards=True,
            warn=False,
        )
    finally:
        venv.close()
    returns = np.asarray(returns, dtype=np.float64)
    reference = spec.reference
    normalized = None if reference is None else float(reference.normalize(float(returns.mean())))
    return Evaluation(returns, np.asarray(lengths, dtype=np.int64), normalized)
