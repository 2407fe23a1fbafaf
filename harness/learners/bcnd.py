"""BCND: behavioral cloning from noisy demonstrations by a self-weighted ensemble.

Sasaki and Yamashina, "Behavioral Cloning from Noisy Demonstrations", ICLR
2021. K policies are trained in R rounds. Round 1 is plain BC for each. In
every later round each policy ``k`` maximizes

    E_{(s, a) in D} [ R(s, a) log pi_k(a|s) ],   R(s, a) = mean_k' pi_old_k'(a|s),

the previous round's ensemble probability of the demonstrated action. Pairs
that the old ensemble finds unlikely, mostly the noise, fade out; the
returned policy is the last round's ensemble mean. No labels, no interaction.

BCND weights pairs, not demonstrations. The harness's weight of a
demonstration is the mean over its pairs of the final ensemble's ``R``,
divided by the largest such mean (so the most trusted demonstration has
weight 1). The diagnostics list, per round, each demonstration's mean ``R``
that round trained with (``round_weights[0]`` is all ones: plain BC).

Our settings. Each policy has our BC's network (two tanh layers of 100 on
standardized observations, SB3's initialization) and its optimizer settings
(Adam 1e-3, 1001 batches of 128 pairs drawn with replacement) per round, each
member drawing its own batches. Every round starts its policies afresh from
new random weights, so a round is a fit of the weighted objective, not a
continuation of the previous one. Departures: no validation snapshot (the
weighted objective has no clean held-out set to select on), and every policy
sees all pairs (the paper also describes training each policy on its own
share of the data).

Box actions, as in the paper's MuJoCo experiments: each member is a
diagonal Gaussian like our BC's (the network gives the mean, one learned
log standard deviation per action dimension, starting at 0), and ``R`` is the
old ensemble's mean density of the demonstrated action. A density is not
bounded by 1, so each round's ``R`` is divided by its largest value: Adam's
steps do not change when the loss is scaled, so the objective is the
paper's, and the weights stay in [0, 1]. The returned policy is the mixture of
the members: greedy, the mean of their means; sampled, a uniformly chosen
member's Gaussian draw.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np
import torch

from harness.learner import FitResult, Learner
from harness.learners.policies import GaussianPolicy, SoftmaxPolicy
from harness.learners.tanh_ensemble import (
    TanhEnsemble,
    member_batches,
    standardized_pairs,
    torch_generator,
)
from harness.learners.transitions import (
    require_supported_spaces,
)
from harness.policy import BoxPolicy, Policy
from harness.task import Task

if TYPE_CHECKING:
    from imitation.data.types import Trajectory


@dataclass(frozen=True)
class BCNDOptions:
    """Options of BCND.

    Attributes:
        n_policies: Policies K in the ensemble; 5, the paper's choice.
        n_rounds: Rounds R (round 1 is plain BC). 5: the round count of the
            public re-implementations we found; the paper's text available to
            us does not settle it.
        n_batches: Adam steps per policy per round (our BC's 1001).
        batch_size: Pairs per step, drawn with replacement (our BC's 128).
        learning_rate: Adam learning rate (our BC's 1e-3).
        hidden_sizes: Widths of each policy's tanh layers.

    """

    n_policies: int = 5
    n_rounds: int = 5
    n_batches: int = 1001
    batch_size: int = 128
    learning_rate: float = 1e-3
    hidden_sizes: tuple[int, ...] = (100, 100)

    def __post_init__(self) -> None:
        for name in ("n_policies", "n_rounds", "n_batches", "batch_size"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}.")


class EnsemblePolicy(Policy):
    """The mean of several softmax policies (``predict`` from :class:`harness.policy.Policy`).

    Args:
        observation_space: Observation space the policy acts in.
        members: The policies averaged.
        seed: Seed of the generator that samples stochastic actions.

    """

    def __init__(
        self, observation_space: gym.Space, members: Sequence[SoftmaxPolicy], seed: int
    ) -> None:
        super().__init__(seed=seed, observation_shape=observation_space.shape)
        self.observation_space = observation_space
        self.members = list(members)

    def action_probabilities(self, observations: np.ndarray) -> np.ndarray:
        """Return the members' mean ``pi(a | s)`` for raw observations, shape ``(N, |A|)``."""
        return np.mean([m.action_probabilities(observations) for m in self.members], axis=0)


class GaussianEnsemblePolicy(BoxPolicy):
    """The equal-weight mixture of diagonal-Gaussian policies over a ``Box``.

    Greedy actions are the mixture's mean (the mean of the members' means);
    a sampled action is a draw from one member chosen uniformly, per row.

    Args:
        action_space: The flat, bounded ``Box`` of the actions.
        members: The Gaussian policies mixed.
        seed: Seed of the generator that chooses members and draws actions.

    """

    def __init__(
        self, action_space: gym.spaces.Box, members: Sequence[GaussianPolicy], seed: int
    ) -> None:
        super().__init__(
            action_space.low,
            action_space.high,
            seed=seed,
            observation_shape=members[0].observation_space.shape,
        )
        self.members = list(members)

    def mean_action(self, observations: np.ndarray) -> np.ndarray:
        """Return the mean of the members' mean actions, shape ``(N, d)``."""
        return np.mean([m.mean_action(observations) for m in self.members], axis=0)

    def draw_action(self, observations: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return, per row, a Gaussian draw of a member chosen uniformly with ``rng``."""
        means = np.stack([m.mean_action(observations) for m in self.members])
        stds = np.exp(np.stack([m.log_std for m in self.members]))
        chosen = rng.integers(len(self.members), size=means.shape[1])
        rows = np.arange(means.shape[1])
        noise = rng.standard_normal(means.shape[1:])
        return means[chosen, rows] + noise * stds[chosen]


def _gaussian_log_density(
    means: torch.Tensor, log_std: torch.Tensor, actions: torch.Tensor
) -> torch.Tensor:
    """Return ``log N(a; mean, diag(exp(log_std))^2)`` per member and pair, shape ``(K, B)``.

    ``means`` is ``(K, B, d)``, ``log_std`` ``(K, d)``, ``actions`` ``(K, B, d)``
    or ``(B, d)``.
    """
    normal = torch.distributions.Normal(means, torch.exp(log_std).unsqueeze(1))
    return normal.log_prob(actions).sum(dim=-1)


class BCND(Learner):
    """BCND (Sasaki and Yamashina 2021): BC ensembles reweighted by their own agreement."""

    Options = BCNDOptions

    def _fit(self, demos: Sequence[Trajectory], task: Task, *, seed: int) -> FitResult:
        opts = self.options
        box = isinstance(task.action_space, gym.spaces.Box)
        out_dim = require_supported_spaces(task, "BCND", box_actions=True)
        rng = np.random.default_rng(seed)
        standardization, x, acts, demo_of_step = standardized_pairs(demos, task, rng)
        steps = np.bincount(demo_of_step, minlength=len(demos))
        generator = torch_generator(seed)
        k = opts.n_policies

        def per_demo_mean(values: torch.Tensor) -> list[float]:
            sums = np.bincount(demo_of_step, weights=values.numpy(), minlength=len(demos))
            return (sums / steps).tolist()

        reward = torch.ones(len(acts))
        round_weights = []
        for _ in range(opts.n_rounds):
            round_weights.append(per_demo_mean(reward))
            ensemble = TanhEnsemble(k, x.shape[1], opts.hidden_sizes, out_dim, generator)
            parameters = list(ensemble.parameters())
            if box:
                log_std = torch.nn.Parameter(torch.zeros(k, out_dim))
                parameters.append(log_std)
            optimizer = torch.optim.Adam(parameters, lr=opts.learning_rate)
            for _ in range(opts.n_batches):
                idx = torch.as_tensor(member_batches(len(acts), k, opts.batch_size, rng))
                if box:
                    log_pi = _gaussian_log_density(ensemble(x[idx]), log_std, acts[idx])
                else:
                    log_probs = torch.log_softmax(ensemble(x[idx]), dim=-1)
                    log_pi = log_probs.gather(-1, acts[idx].unsqueeze(-1)).squeeze(-1)
                # Sum over members of each member's mean weighted loss.
                loss = -(reward[idx] * log_pi).mean(dim=1).sum()
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
            with torch.no_grad():
                if box:
                    log_density = _gaussian_log_density(ensemble(x), log_std, acts)
                    log_mean = torch.logsumexp(log_density, dim=0) - math.log(k)
                    reward = torch.exp(log_mean - log_mean.max())
                else:
                    probs = torch.softmax(ensemble(x), dim=-1)
                    reward = probs.gather(-1, acts.expand(k, -1).unsqueeze(-1)).squeeze(-1).mean(0)

        final = np.asarray(per_demo_mean(reward))
        policy: Policy
        if box:
            stds = log_std.detach().numpy()
            policy = GaussianEnsemblePolicy(
                task.action_space,
                [
                    GaussianPolicy(
                        task.observation_space,
                        task.action_space,
                        standardization,
                        ensemble.member_layers(m),
                        stds[m],
                        seed,
                    )
                    for m in range(k)
                ],
                seed,
            )
        else:
            members = [
                SoftmaxPolicy(
                    task.observation_space, standardization, ensemble.member_layers(m), seed
                )
                for m in range(k)
            ]
            policy = EnsemblePolicy(task.observation_space, members, seed)
        return FitResult(
            policy=policy,
            weights=final / final.max(),
            diagnostics={"round_weights": round_weights, "final_weights": final.tolist()},
        )
