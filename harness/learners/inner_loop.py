"""The reinforcement-learning step of apprenticeship learning.

Ho et al. (2016) take one TRPO step per iteration on a batch of at least
5000 state-action pairs (max KL 0.01, conjugate-gradient damping 0.1,
discount 0.995, GAE lambda 0.97, no entropy bonus). sb3-contrib's TRPO does
exactly that per rollout; stable-baselines3's PPO (several clipped epochs per
rollout) is the faster alternative. Both train the paper's policy shape
(:func:`harness.learners.policies.actor_critic_kwargs`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import VecEnv

InnerLoop = Literal["trpo", "ppo"]


@dataclass(frozen=True)
class InnerLoopSettings:
    """Hyperparameters of the policy step.

    Attributes:
        inner_loop: ``"trpo"`` (sb3-contrib, the paper's choice) or ``"ppo"`` (SB3).
        gamma: Discount factor.
        gae_lambda: GAE lambda.
        max_kl: TRPO's KL bound per step.
        cg_damping: TRPO's conjugate-gradient damping.
        critic_learning_rate: TRPO's value-function learning rate (Adam).
        critic_updates: TRPO's value-function epochs per rollout.
        critic_batch_size: TRPO's value-function minibatch size.
        ppo_learning_rate: PPO's learning rate (Adam, actor and critic).
        ppo_epochs: PPO's epochs per rollout.
        ppo_batch_size: PPO's minibatch size.
        ppo_clip: PPO's clip range.

    """

    inner_loop: InnerLoop = "trpo"
    gamma: float = 0.995
    gae_lambda: float = 0.97
    max_kl: float = 0.01
    cg_damping: float = 0.1
    critic_learning_rate: float = 1e-3
    critic_updates: int = 10
    critic_batch_size: int = 125
    ppo_learning_rate: float = 3e-4
    ppo_epochs: int = 10
    ppo_batch_size: int = 250
    ppo_clip: float = 0.2


def make_inner_loop(
    settings: InnerLoopSettings,
    venv: VecEnv,
    *,
    n_steps: int,
    policy_kwargs: dict[str, Any],
    seed: int,
) -> OnPolicyAlgorithm:
    """Build the on-policy algorithm that takes one policy step per rollout.

    Args:
        settings: The hyperparameters.
        venv: The environments, already wrapped with the learned reward.
        n_steps: Steps per environment per rollout (the batch is
            ``n_steps * venv.num_envs`` state-action pairs).
        policy_kwargs: Shape of the policy (see ``actor_critic_kwargs``).
        seed: Seeds the networks, the action sampling and the environments.

    """
    common: dict[str, Any] = {
        "n_steps": n_steps,
        "gamma": settings.gamma,
        "gae_lambda": settings.gae_lambda,
        "policy_kwargs": policy_kwargs,
        "seed": seed,
        "device": "cpu",
        "verbose": 0,
    }
    if settings.inner_loop == "trpo":
        from sb3_contrib import TRPO

        return TRPO(
            ActorCriticPolicy,
            venv,
            learning_rate=settings.critic_learning_rate,
            batch_size=settings.critic_batch_size,
            cg_damping=settings.cg_damping,
            target_kl=settings.max_kl,
            n_critic_updates=settings.critic_updates,
            **common,
        )
    if settings.inner_loop == "ppo":
        from stable_baselines3 import PPO

        return PPO(
            ActorCriticPolicy,
            venv,
            learning_rate=settings.ppo_learning_rate,
            batch_size=settings.ppo_batch_size,
            n_epochs=settings.ppo_epochs,
            clip_range=settings.ppo_clip,
            ent_coef=0.0,
            **common,
        )
    raise ValueError(f"inner_loop must be 'trpo' or 'ppo', got {settings.inner_loop!r}.")
