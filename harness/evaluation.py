"""Evaluating a policy's return in a registered environment."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness.envs.spec import EnvSpec
from harness.learner import Policy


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
    """Run ``policy`` for ``episodes`` episodes with stable-baselines3's ``evaluate_policy``.

    The environment is reset with ``seed`` once, so the same policy and seed
    give the same returns. Actions are greedy unless ``deterministic`` is false.
    A multi-agent spec (``kind != "gymnasium"``) evaluates itself: its
    ``evaluate`` method runs ``policy`` for every agent and returns team returns.
    """
    if spec.kind != "gymnasium":
        return spec.evaluate(policy, episodes=episodes, seed=seed, deterministic=deterministic)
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
