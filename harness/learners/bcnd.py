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

Discrete actions only, for now: the paper defines BCND for continuous
actions too (its MuJoCo experiments weight pairs by the ensemble's Gaussian
density), but this implementation's ensemble is a softmax one
(:mod:`harness.learners.tanh_ensemble`); a continuous task raises an error
naming the space.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np
import torch

from harness.learner import FitResult, Learner
from harness.learners.policies import SoftmaxPolicy
from harness.learners.tanh_ensemble import (
    TanhEnsemble,
    member_batches,
    standardized_pairs,
    torch_generator,
)
from harness.learners.transitions import (
    require_supported_spaces,
)
from harness.policy import Policy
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


class BCND(Learner):
    """BCND (Sasaki and Yamashina 2021): BC ensembles reweighted by their own agreement."""

    Options = BCNDOptions

    def _fit(self, demos: Sequence[Trajectory], task: Task, *, seed: int) -> FitResult:
        opts = self.options
        n_actions = require_supported_spaces(task, "BCND")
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
            ensemble = TanhEnsemble(k, x.shape[1], opts.hidden_sizes, n_actions, generator)
            optimizer = torch.optim.Adam(ensemble.parameters(), lr=opts.learning_rate)
            for _ in range(opts.n_batches):
                idx = torch.as_tensor(member_batches(len(acts), k, opts.batch_size, rng))
                log_probs = torch.log_softmax(ensemble(x[idx]), dim=-1)
                log_pi = log_probs.gather(-1, acts[idx].unsqueeze(-1)).squeeze(-1)
                # Sum over members of each member's mean weighted loss.
                loss = -(reward[idx] * log_pi).mean(dim=1).sum()
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
            with torch.no_grad():
                probs = torch.softmax(ensemble(x), dim=-1)
                reward = probs.gather(-1, acts.expand(k, -1).unsqueeze(-1)).squeeze(-1).mean(0)

        final = np.asarray(per_demo_mean(reward))
        members = [
            SoftmaxPolicy(task.observation_space, standardization, ensemble.member_layers(m), seed)
            for m in range(k)
        ]
        return FitResult(
            policy=EnsemblePolicy(task.observation_space, members, seed),
            weights=final / final.max(),
            diagnostics={"round_weights": round_weights, "final_weights": final.tolist()},
        )
