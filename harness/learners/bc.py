"""Behavioural cloning with a fixed training budget.

imitation's :class:`imitation.algorithms.bc.BC` minimizes the negative
log-likelihood of the demonstrated actions under the paper's softmax policy
(:mod:`harness.learners.policies`) with Adam (learning rate 1e-3) on batches
of 128 pairs drawn with replacement from every demonstrated pair, for 1001
batches (Ho, Gupta and Ermon 2016, whose settings the RM-ENT paper reuses).
The network after the last batch is the policy returned, as imitation's BC
returns it.

Ho et al. instead hold out 30% of the pairs and keep the snapshot with the
best held-out likelihood. With a stochastic expert that splits its choices
between optimal actions (the grid world's expert picks up or right at
random), that rule keeps the untrained first snapshot: every trained one is
confident about one of the tied actions and so loses likelihood on held-out
pairs where the expert took the other. On development seeds (100-102; the
comparison is in ``benchmarks/results/bc-selection-dev/``) it scored -0.03
normalized in the grid world on two of three seeds, where the fixed budget
reaches the expert on all three, and the fixed budget matched or beat
held-out selection (by accuracy, on whole held-out demonstrations) in
CartPole, MountainCar and Acrobot.

A learning curve comes with every fit: the log-likelihood and accuracy
(share of pairs whose greedy action is the demonstrated one) on the training
pairs every ``check_every`` batches and after the last.

For a ``Box`` action space the policy is the same network giving the mean of
a diagonal Gaussian with a learned log standard deviation
(:class:`~harness.learners.policies.GaussianPolicy`); BC then maximizes the
Gaussian log-likelihood with the same budget, and the curve's accuracy is
replaced by the mean squared error of the (unclipped) mean action.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np
import torch

from harness.learner import FitResult, Learner
from harness.learners.policies import Standardization, fitted_policy, make_actor_critic
from harness.learners.transitions import demo_transitions, require_supported_spaces
from harness.task import Task

if TYPE_CHECKING:
    from imitation.data.types import Trajectory
    from stable_baselines3.common.policies import ActorCriticPolicy


@dataclass(frozen=True)
class BCOptions:
    """Options of behavioural cloning.

    Attributes:
        batch_size: Pairs per gradient step, drawn with replacement.
        n_batches: Gradient steps in total; the network after the last is returned.
        learning_rate: Adam learning rate.
        check_every: Gradient steps between two points of the learning curve
            (the first follows the first step, the last the last step).
        hidden_sizes: Widths of the policy's tanh layers.
        ent_weight: Weight of imitation's entropy bonus (0: plain likelihood).
        l2_weight: Weight of imitation's l2 penalty on the parameters.
        subsample: Keep every ``subsample``-th pair per trajectory (random offset).

    """

    batch_size: int = 128
    n_batches: int = 1001
    learning_rate: float = 1e-3
    check_every: int = 100
    hidden_sizes: tuple[int, ...] = (100, 100)
    ent_weight: float = 0.0
    l2_weight: float = 0.0
    subsample: int = 1


def _batches_with_replacement(
    obs: np.ndarray, acts: np.ndarray, batch_size: int, rng: np.random.Generator
) -> Iterator[dict[str, np.ndarray]]:
    """Yield batches of ``batch_size`` pairs drawn uniformly with replacement, forever."""
    while True:
        idx = rng.integers(len(acts), size=batch_size)
        yield {"obs": obs[idx], "acts": acts[idx]}


def _fit_scores(
    policy: ActorCriticPolicy, obs: np.ndarray, acts: np.ndarray
) -> tuple[float, float]:
    """Return the mean log-likelihood of ``acts`` and the share of greedy actions equal to them."""
    with torch.no_grad():
        obs_tensor, _ = policy.obs_to_tensor(obs)
        distribution = policy.get_distribution(obs_tensor).distribution
        log_prob = distribution.log_prob(torch.as_tensor(acts))
        greedy = distribution.probs.argmax(dim=1).numpy()
    return float(log_prob.mean()), float(np.mean(greedy == acts))


def _gaussian_fit_scores(
    policy: ActorCriticPolicy, obs: np.ndarray, acts: np.ndarray
) -> tuple[float, float]:
    """Return the mean Gaussian log-likelihood of ``acts`` and the mean's squared error."""
    with torch.no_grad():
        obs_tensor, _ = policy.obs_to_tensor(obs)
        distribution = policy.get_distribution(obs_tensor)
        log_prob = distribution.log_prob(torch.as_tensor(acts))
        mean = distribution.distribution.mean.numpy()
    return float(log_prob.mean()), float(np.mean((mean - acts) ** 2))


class BC(Learner):
    """Behavioural cloning (imitation's BC) with the paper's softmax (or Gaussian) policy."""

    Options = BCOptions

    def _fit(self, demos: Sequence[Trajectory], task: Task, *, seed: int) -> FitResult:
        from imitation.algorithms import bc
        from imitation.util.logger import HierarchicalLogger
        from stable_baselines3.common.logger import Logger

        opts = self.options
        require_supported_spaces(task, "BC", box_actions=True)
        if opts.n_batches < 1 or opts.check_every < 1:
            raise ValueError(
                f"n_batches and check_every must be >= 1, got {opts.n_batches} and "
                f"{opts.check_every}."
            )
        rng = np.random.default_rng(seed)
        obs, acts = demo_transitions(demos, task, subsample=opts.subsample, rng=rng)
        standardization = Standardization.fit(obs, task.observation_space)
        policy = make_actor_critic(
            task.observation_space, task.action_space, standardization, opts.hidden_sizes
        )
        trainer = bc.BC(
            observation_space=task.observation_space,
            action_space=task.action_space,
            rng=rng,
            policy=policy,
            demonstrations=_batches_with_replacement(obs, acts, opts.batch_size, rng),
            batch_size=opts.batch_size,
            optimizer_kwargs={"lr": opts.learning_rate},
            ent_weight=opts.ent_weight,
            l2_weight=opts.l2_weight,
            device="cpu",
            # A logger without outputs: sweeps run thousands of fits.
            custom_logger=HierarchicalLogger(Logger(None, []), []),
        )

        if isinstance(task.action_space, gym.spaces.Box):
            scores, second = _gaussian_fit_scores, "mean_squared_error"
        else:
            scores, second = _fit_scores, "accuracy"
        curve: dict[str, list[float]] = {"batches": [], "log_likelihood": [], second: []}
        steps = 0

        def record() -> None:
            nonlocal steps
            steps += 1
            if (steps - 1) % opts.check_every and steps != opts.n_batches:
                return
            log_likelihood, fit = scores(trainer.policy, obs, acts)
            curve["batches"].append(steps)
            curve["log_likelihood"].append(log_likelihood)
            curve[second].append(fit)

        with warnings.catch_warnings():
            # imitation's BC logs its first batch's loss tensors with float(); harmless.
            warnings.filterwarnings("ignore", "Converting a tensor with requires_grad", UserWarning)
            trainer.train(n_batches=opts.n_batches, on_batch_end=record, progress_bar=False)
        return FitResult(
            policy=fitted_policy(trainer.policy, standardization, seed),
            diagnostics={"train_pairs": len(acts), "batches": steps, "learning_curve": curve},
        )
