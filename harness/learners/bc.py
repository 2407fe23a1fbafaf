"""Behavioural cloning with early stopping on held-out transitions.

BC as the RM-ENT paper runs it (the settings of Ho, Gupta and Ermon 2016):
imitation's :class:`imitation.algorithms.bc.BC` minimizes the negative
log-likelihood of the expert actions under the paper's softmax policy
(:mod:`harness.learners.policies`) with Adam (learning rate 1e-3) on batches
of 128 pairs drawn with replacement, for 1001 batches. The pairs are split
70/30 at random into training and validation sets; every 100 batches the
validation log-likelihood is measured, and the snapshot with the best one is
the policy returned.
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import torch

from harness.learner import FitResult, Learner
from harness.learners.policies import SoftmaxPolicy, Standardization, make_actor_critic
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
        n_batches: Gradient steps in total.
        learning_rate: Adam learning rate.
        validation_share: Share of the pairs held out to pick the snapshot.
        check_every: Gradient steps between validation checks (the first
            check follows the first step).
        hidden_sizes: Widths of the policy's tanh layers.
        ent_weight: Weight of imitation's entropy bonus (0: plain likelihood).
        l2_weight: Weight of imitation's l2 penalty on the parameters.
        subsample: Keep every ``subsample``-th pair per trajectory (random offset).

    """

    batch_size: int = 128
    n_batches: int = 1001
    learning_rate: float = 1e-3
    validation_share: float = 0.3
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


def _mean_log_likelihood(policy: ActorCriticPolicy, obs: np.ndarray, acts: np.ndarray) -> float:
    with torch.no_grad():
        obs_tensor, _ = policy.obs_to_tensor(obs)
        _, log_prob, _ = policy.evaluate_actions(obs_tensor, torch.as_tensor(acts))
    return float(log_prob.mean())


class BC(Learner):
    """Behavioural cloning (imitation's BC) with the paper's softmax policy and early stopping."""

    Options = BCOptions

    def _fit(self, demos: Sequence[Trajectory], task: Task, *, seed: int) -> FitResult:
        from imitation.algorithms import bc
        from imitation.util.logger import HierarchicalLogger
        from stable_baselines3.common.logger import Logger

        opts = self.options
        require_supported_spaces(task, "BC")
        if not 0 < opts.validation_share < 1:
            raise ValueError(f"validation_share must lie in (0, 1), got {opts.validation_share}.")
        rng = np.random.default_rng(seed)
        obs, acts = demo_transitions(demos, task, subsample=opts.subsample, rng=rng)
        n_val = round(opts.validation_share * len(acts))
        if n_val < 1 or n_val == len(acts):
            raise ValueError(
                f"BC cannot split {len(acts)} transitions into training and validation "
                f"sets with validation_share={opts.validation_share}."
            )
        order = rng.permutation(len(acts))
        val, train = order[:n_val], order[n_val:]

        standardization = Standardization.fit(obs, task.observation_space)
        policy = make_actor_critic(
            task.observation_space, task.action_space, standardization, opts.hidden_sizes
        )
        trainer = bc.BC(
            observation_space=task.observation_space,
            action_space=task.action_space,
            rng=rng,
            policy=policy,
            demonstrations=_batches_with_replacement(obs[train], acts[train], opts.batch_size, rng),
            batch_size=opts.batch_size,
            optimizer_kwargs={"lr": opts.learning_rate},
            ent_weight=opts.ent_weight,
            l2_weight=opts.l2_weight,
            device="cpu",
            # A logger without outputs: sweeps run thousands of fits.
            custom_logger=HierarchicalLogger(Logger(None, []), []),
        )

        checks: list[int] = []
        likelihoods: list[float] = []
        best: dict[str, torch.Tensor] = {}
        steps = 0

        def check() -> None:
            nonlocal steps, best
            steps += 1
            if (steps - 1) % opts.check_every:
                return
            likelihood = _mean_log_likelihood(trainer.policy, obs[val], acts[val])
            if not likelihoods or likelihood > max(likelihoods):
                best = copy.deepcopy(trainer.policy.state_dict())
            checks.append(steps)
            likelihoods.append(likelihood)

        with warnings.catch_warnings():
            # imitation's BC logs its first batch's loss tensors with float(); harmless.
            warnings.filterwarnings("ignore", "Converting a tensor with requires_grad", UserWarning)
            trainer.train(n_batches=opts.n_batches, on_batch_end=check, progress_bar=False)
        trainer.policy.load_state_dict(best)
        best_index = int(np.argmax(likelihoods))
        return FitResult(
            policy=SoftmaxPolicy.from_actor_critic(trainer.policy, standardization, seed),
            diagnostics={
                "train_pairs": len(train),
                "validation_pairs": n_val,
                "checks": checks,
                "validation_log_likelihood": likelihoods,
                "best_batch": checks[best_index],
            },
        )
