"""Apprenticeship learning with a linear cost: FEM and GTAL.

Ho, Gupta and Ermon, "Model-free imitation learning with policy
optimization" (ICML 2016), https://arxiv.org/abs/1605.08478, the baselines of
the RM-ENT paper. Both methods solve ``min_pi max_w w . (mu_expert -
mu_pi)`` over linear rewards ``w . phi(s, a)``
(:mod:`harness.learners.linear_cost`) and differ only in the reward class
(:mod:`harness.learners.reward_classes`): the unit l2 ball (FEM) or the
simplex over ``[phi, -phi]`` (GTAL). Each iteration:

1. sample a batch of at least ``steps_per_iteration`` state-action pairs with
   the current policy in environments whose reward is the current linear
   reward, shifted by how the task ends (imitation's ``RewardVecEnvWrapper``);
2. take one policy step on that batch (TRPO as in the paper, or PPO);
3. refit the reward: the adversary's best response to the gap between the
   expert's feature expectation and that batch's.

Box actions work the same way: TRPO (or PPO) trains a diagonal-Gaussian
policy of the same network shape, and the linear reward is over the
continuous features of :class:`~harness.learners.linear_cost.BoxLinearCostFeatures`.

The true environment returns of the training episodes are recorded per
iteration, so a learning curve (return against environment steps) comes
with every fit; the steps used are the fit's ``env_steps``.
"""

from __future__ import annotations

import abc
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from harness.learner import FitResult, Learner
from harness.learners.inner_loop import InnerLoopSettings, make_inner_loop
from harness.learners.linear_cost import (
    BoxLinearCostFeatures,
    LinearCostFeatures,
    LinearReward,
    RunningShift,
    cost_features,
)
from harness.learners.policies import Standardization, actor_critic_kwargs, fitted_policy
from harness.learners.reward_classes import (
    L2Ball,
    MultiplicativeWeights,
    RewardClass,
    SimplexBestResponse,
)
from harness.learners.transitions import demo_transitions, require_supported_spaces
from harness.task import Task

if TYPE_CHECKING:
    from imitation.data.types import Trajectory
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
    from stable_baselines3.common.vec_env import VecEnv


@dataclass(frozen=True)
class ApprenticeshipOptions(InnerLoopSettings):
    """Options of FEM and GTAL (the inner-loop fields are documented on ``InnerLoopSettings``).

    Attributes:
        env_steps: Most environment steps to use; ``None`` uses the task's
            whole budget, and a value never raises it.
        steps_per_iteration: Least state-action pairs sampled per iteration
            (rounded up to a multiple of ``n_envs``).
        min_iterations: Fewest policy iterations to split the budget into:
            when it holds fewer than this many batches of
            ``steps_per_iteration``, each batch shrinks to ``budget /
            min_iterations`` pairs (at least one step per environment). 1,
            the default, never shrinks the paper's batches; a short budget
            (20,000 steps in the grid world: 4 TRPO steps of 5,000) then
            leaves the policy near uniform.
        n_envs: Environments stepped side by side (in one process) while sampling.
        hidden_sizes: Widths of the policy's tanh layers.
        value_hidden_sizes: Widths of the critic's tanh layers.
        subsample: Keep every ``subsample``-th expert pair per trajectory
            (random offset) when computing the expert's statistics.

    """

    env_steps: int | None = None
    steps_per_iteration: int = 5000
    min_iterations: int = 1
    n_envs: int = 8
    hidden_sizes: tuple[int, ...] = (100, 100)
    value_hidden_sizes: tuple[int, ...] = (100, 100)
    subsample: int = 1

    def iteration_plan(self, budget: int) -> tuple[int, int]:
        """Return the steps per environment of a batch and the iterations ``budget`` holds.

        A batch is ``n_envs`` times the first; the iterations are the whole
        batches that fit ``budget`` (0 when not even one does).
        """
        per_iteration = self.steps_per_iteration
        if self.min_iterations > 1:
            per_iteration = min(per_iteration, budget // self.min_iterations)
        n_steps = max(1, math.ceil(per_iteration / self.n_envs))
        return n_steps, budget // (n_steps * self.n_envs)

    def make_policy_step(
        self, venv: VecEnv, standardization: Standardization, *, n_steps: int, seed: int
    ) -> OnPolicyAlgorithm:
        """Build the inner loop (:func:`make_inner_loop`) with these options' policy shape."""
        return make_inner_loop(
            self,
            venv,
            n_steps=n_steps,
            policy_kwargs=actor_critic_kwargs(
                standardization, self.hidden_sizes, self.value_hidden_sizes
            ),
            seed=seed,
        )


@dataclass(frozen=True)
class GTALOptions(ApprenticeshipOptions):
    """Options of GTAL.

    Attributes:
        update: ``"best-response"`` jumps to the best simplex vertex each
            iteration (Ho et al.'s code); ``"mwal"`` moves by multiplicative
            weights (Syed and Schapire's MWAL).
        mwal_step: Learning rate of the multiplicative-weights update.

    """

    update: Literal["best-response", "mwal"] = "best-response"
    mwal_step: float = 1.0


class _ApprenticeshipCallback(BaseCallback):
    """Refits the reward after every rollout and records the learning curve."""

    def __init__(
        self,
        features: LinearCostFeatures | BoxLinearCostFeatures,
        expert_expectation: np.ndarray,
        reward_class: RewardClass,
        weights: np.ndarray,
        reward: LinearReward,
    ) -> None:
        super().__init__()
        self.features = features
        self.expert_expectation = expert_expectation
        self.reward_class = reward_class
        self.weights = weights
        self.reward = reward
        self.curve: dict[str, list[Any]] = {
            "env_steps": [],
            "mean_return": [],
            "episodes": [],
            "margin": [],
        }
        self._returns: list[float] = []

    def _on_step(self) -> bool:
        # Monitor sits below the reward wrapper, so "episode" holds the true return.
        for info in self.locals["infos"]:
            if "episode" in info:
                self._returns.append(float(info["episode"]["r"]))
        return True

    def _on_rollout_end(self) -> None:
        buffer = self.model.rollout_buffer
        obs = buffer.observations.reshape((-1, *self.features.observation_space.shape))
        acts = buffer.actions.reshape(len(obs), -1)
        gap = self.expert_expectation - self.features.expectation(obs, acts)
        self.curve["env_steps"].append(int(self.model.num_timesteps))
        self.curve["mean_return"].append(float(np.mean(self._returns)) if self._returns else None)
        self.curve["episodes"].append(len(self._returns))
        self.curve["margin"].append(self.reward_class.margin(gap))
        self._returns = []
        self.weights = self.reward_class.update(self.weights, gap)
        self.reward.weights = self.reward_class.reward_weights(self.weights)


class Apprenticeship(Learner, abc.ABC):
    """Shared loop of FEM and GTAL; subclasses choose the reward class."""

    Options = ApprenticeshipOptions

    @abc.abstractmethod
    def reward_class(self) -> RewardClass:
        """Return the adversary's reward class."""

    def _fit(self, demos: Sequence[Trajectory], task: Task, *, seed: int) -> FitResult:
        from imitation.rewards.reward_wrapper import RewardVecEnvWrapper
        from stable_baselines3.common.monitor import Monitor
        from stable_baselines3.common.vec_env import DummyVecEnv

        opts = self.options
        name = type(self).__name__
        require_supported_spaces(task, name, box_actions=True)
        rng = np.random.default_rng(seed)
        if opts.min_iterations < 1:
            raise ValueError(f"min_iterations must be >= 1, got {opts.min_iterations}.")
        budget = task.env_step_budget
        if opts.env_steps is not None:
            budget = min(budget, opts.env_steps)
        n_steps, iterations = opts.iteration_plan(budget)
        batch = n_steps * opts.n_envs
        if iterations < 1:
            raise ValueError(
                f"{name} has a budget of {budget} environment steps (task '{task.env}' allows "
                f"{task.env_step_budget}, option env_steps={opts.env_steps}), less than one "
                f"iteration of {batch} steps ({n_steps} steps x {opts.n_envs} envs)."
            )

        obs, acts = demo_transitions(demos, task, subsample=opts.subsample, rng=rng)
        standardization = Standardization.fit(obs, task.observation_space)
        features = cost_features(task.observation_space, standardization, task.action_space)
        reward_class = self.reward_class()
        weights = reward_class.initial(features.dim, rng)
        reward = LinearReward(
            features, reward_class.reward_weights(weights), RunningShift(task.episode_end)
        )
        venv = RewardVecEnvWrapper(
            DummyVecEnv([lambda: Monitor(task.make_env())] * opts.n_envs), reward
        )
        callback = _ApprenticeshipCallback(
            features, features.expectation(obs, acts), reward_class, weights, reward
        )
        try:
            model = opts.make_policy_step(venv, standardization, n_steps=n_steps, seed=seed)
            with warnings.catch_warnings():
                # imitation's reward wrapper warns on every scalar (Discrete) terminal observation.
                warnings.filterwarnings("ignore", "tried to wrap", UserWarning)
                model.learn(total_timesteps=iterations * batch, callback=callback)
        finally:
            venv.close()
        policy = fitted_policy(model.policy, standardization, seed)
        return FitResult(
            policy=policy,
            env_steps=int(model.num_timesteps),
            diagnostics={
                "inner_loop": opts.inner_loop,
                "reward_class": type(reward_class).__name__,
                "iterations": iterations,
                "steps_per_iteration": batch,
                "env_step_budget": budget,
                "feature_dim": features.dim,
                "expert_pairs": len(acts),
                "episode_end": task.episode_end,
                "reward_bound": reward.shift.bound,
                "curve": callback.curve,
            },
        )


class FEM(Apprenticeship):
    """Feature expectation matching (Ho et al. 2016): l2-ball linear reward, TRPO inner loop."""

    def reward_class(self) -> RewardClass:
        """Return the unit l2 ball."""
        return L2Ball()


class GTAL(Apprenticeship):
    """Game-theoretic apprenticeship learning (Ho et al. 2016): simplex linear reward, TRPO."""

    Options = GTALOptions

    def reward_class(self) -> RewardClass:
        """Return the simplex, updated by best response or multiplicative weights."""
        if self.options.update == "mwal":
            return MultiplicativeWeights(self.options.mwal_step)
        return SimplexBestResponse()
