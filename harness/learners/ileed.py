"""ILEED: imitation learning by estimating the expertise of demonstrators.

Beliaev, Shih, Ermon, Sadigh and Pedarsani, "Imitation Learning by Estimating
Expertise of Demonstrators", ICML 2022 (reference code:
github.com/Stanford-ILIAD/ILEED, ``ileed/functions/learn.py``). Demonstrator
``i`` acts optimally at state ``s`` with probability
``sigma_i(s) = sigmoid(omega_i · g(s))`` and uniformly among the other actions
otherwise, so a demonstrated action has likelihood

    sigma_i(s) pi(a|s) + (1 - sigma_i(s)) (1 - pi(a|s)) / (|A| - 1),

where ``pi`` is the policy network and ``g`` a state embedding. ``pi``, ``g``
and every ``omega_i`` are fitted jointly by minimizing the negative
log-likelihood with Adam (learning rate 1e-3 for the networks, 1e-2 for
``omega``, as the reference), from several random restarts; the restart with
the lowest final loss on all pairs is kept. The policy is ``pi``; a
demonstration's weight is its demonstrator's mean ``sigma`` over its states.

Demonstrators. By default every demonstration is its own demonstrator. A
dataset that knows who demonstrated what says so per trajectory in its
``infos``: ``trajectory.infos[0]["demonstrator"]`` (any JSON value; the first
step's info is read), and trajectories with equal ids share one ``omega``.
Trajectories without the key keep a demonstrator of their own.

Departures from the reference: ``pi`` and ``g`` have our BC's shape (two
tanh layers of 100 on standardized observations; the reference uses one
hidden layer of 4) so that differences to BC come from the method; training
uses minibatches of pairs (the reference takes full-batch steps, which would
cost a pass over every pair per step); the likelihood is evaluated in log
space; the optional latent-transition loss is not implemented; the restarts
train side by side (:mod:`harness.learners.tanh_ensemble`).

Discrete actions only: the paper's model is over discrete actions (the
non-expert plays uniformly among the ``|A| - 1`` others, and its experiments
are MiniGrid, Chess and Connect4); a continuous task raises an error naming
the space.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import torch

from harness.learner import FitResult, Learner
from harness.learners.policies import SoftmaxPolicy
from harness.learners.tanh_ensemble import (
    TanhEnsemble,
    log_complement,
    member_batches,
    standardized_pairs,
    torch_generator,
)
from harness.learners.transitions import (
    require_supported_spaces,
)
from harness.task import Task

if TYPE_CHECKING:
    from imitation.data.types import Trajectory

#: Key of ``trajectory.infos[0]`` that names a trajectory's demonstrator.
DEMONSTRATOR_KEY = "demonstrator"


@dataclass(frozen=True)
class ILEEDOptions:
    """Options of ILEED.

    Attributes:
        restarts: Independent random restarts; the lowest final loss wins.
            The reference runs 20 full-batch restarts; 3 minibatch restarts
            keep a fit near BC's cost while still guarding against the
            flipped solution (``pi`` the anti-expert, every ``sigma`` near 0).
        n_batches: Adam steps per restart (the reference takes 2000 full-batch steps).
        batch_size: Pairs per step, drawn with replacement (as our BC).
        learning_rate: Adam learning rate of ``pi`` and ``g`` (reference 1e-3).
        omega_learning_rate: Adam learning rate of the ``omega_i`` (reference 1e-2).
        embed_dim: Width of the embedding ``g(s)`` and of each ``omega_i``
            (reference default 2).
        hidden_sizes: Widths of the tanh layers of ``pi`` and of ``g``.

    """

    restarts: int = 3
    n_batches: int = 2000
    batch_size: int = 128
    learning_rate: float = 1e-3
    omega_learning_rate: float = 1e-2
    embed_dim: int = 2
    hidden_sizes: tuple[int, ...] = (100, 100)

    def __post_init__(self) -> None:
        for name in ("restarts", "n_batches", "batch_size", "embed_dim"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}.")


def demonstrator_ids(demos: Sequence[Trajectory]) -> tuple[np.ndarray, int, bool]:
    """Map each demonstration to a demonstrator index.

    Returns:
        The index of each demonstration's demonstrator ``(D,)``, numbered in
        order of first appearance; the number of demonstrators; and whether
        any trajectory named its demonstrator (``infos[0]`` has
        :data:`DEMONSTRATOR_KEY`).

    """
    index: dict[Hashable, int] = {}
    of_demo = []
    any_named = False
    for d, traj in enumerate(demos):
        infos = traj.infos
        named = infos is not None and len(infos) > 0 and DEMONSTRATOR_KEY in infos[0]
        any_named |= named
        # An unnamed demonstration's key cannot equal any id a dataset can hold.
        key = ("named", _hashable(infos[0][DEMONSTRATOR_KEY])) if named else ("own", d)
        of_demo.append(index.setdefault(key, len(index)))
    return np.asarray(of_demo, dtype=np.int64), len(index), any_named


def _hashable(value: object) -> Hashable:
    # JSON lists come back as lists; a tuple names the same demonstrator.
    return tuple(value) if isinstance(value, list) else value  # type: ignore[return-value]


def log_likelihood(
    policy_logits: torch.Tensor,
    embedding: torch.Tensor,
    omega: torch.Tensor,
    actions: torch.Tensor,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Return the log-likelihood of each demonstrated action and ``sigma`` there.

    Args:
        policy_logits: ``pi``'s logits ``(K, B, |A|)``.
        embedding: ``g(s)`` ``(K, B, e)``.
        omega: Each pair's demonstrator's vector ``(K, B, e)``.
        actions: Demonstrated actions ``(K, B)``.

    Returns:
        ``log(sigma pi(a|s) + (1 - sigma)(1 - pi(a|s)) / (|A| - 1))`` and
        ``sigma``, both ``(K, B)``.

    """
    n_actions = policy_logits.shape[-1]
    log_probs = torch.log_softmax(policy_logits, dim=-1)
    index = actions.unsqueeze(-1)
    log_pi = log_probs.gather(-1, index).squeeze(-1)
    log_not_pi = log_complement(log_probs).gather(-1, index).squeeze(-1)
    score = (embedding * omega).sum(dim=-1)
    expert = torch.nn.functional.logsigmoid(score) + log_pi
    noise = torch.nn.functional.logsigmoid(-score) + log_not_pi - math.log(n_actions - 1)
    return torch.logaddexp(expert, noise), torch.sigmoid(score)


class ILEED(Learner):
    """ILEED (Beliaev et al. 2022): a policy and a learned expertise per demonstrator."""

    Options = ILEEDOptions

    def _fit(self, demos: Sequence[Trajectory], task: Task, *, seed: int) -> FitResult:
        opts = self.options
        n_actions = require_supported_spaces(task, "ILEED")
        if n_actions < 2:
            raise ValueError("ILEED needs at least two actions (its noise model picks another).")
        rng = np.random.default_rng(seed)
        standardization, x, acts, demo_of_step = standardized_pairs(demos, task, rng)
        demonstrator_of_demo, n_demonstrators, named = demonstrator_ids(demos)
        who = torch.as_tensor(demonstrator_of_demo[demo_of_step])

        k = opts.restarts
        generator = torch_generator(seed)
        policy_net = TanhEnsemble(k, x.shape[1], opts.hidden_sizes, n_actions, generator)
        embed_net = TanhEnsemble(k, x.shape[1], opts.hidden_sizes, opts.embed_dim, generator)
        omega = torch.nn.Parameter(
            torch.randn(k, n_demonstrators, opts.embed_dim, generator=generator)
        )
        network_optimizer = torch.optim.Adam(
            [*policy_net.parameters(), *embed_net.parameters()], lr=opts.learning_rate
        )
        omega_optimizer = torch.optim.Adam([omega], lr=opts.omega_learning_rate)
        members = torch.arange(k).unsqueeze(1)

        def evaluate(idx: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
            # idx: (K, B) pair indices, one row per restart.
            inputs = x[idx]
            return log_likelihood(
                policy_net(inputs), embed_net(inputs), omega[members, who[idx]], acts[idx]
            )

        for _ in range(opts.n_batches):
            idx = torch.as_tensor(member_batches(len(acts), k, opts.batch_size, rng))
            # Sum over restarts of each restart's mean loss: K independent fits.
            loss = -evaluate(idx)[0].mean(dim=1).sum()
            network_optimizer.zero_grad()
            omega_optimizer.zero_grad()
            loss.backward()
            network_optimizer.step()
            omega_optimizer.step()

        with torch.no_grad():
            every = torch.arange(len(acts)).expand(k, len(acts))
            pair_log_likelihood, sigma = evaluate(every)
        final_losses = (-pair_log_likelihood.mean(dim=1)).numpy().astype(np.float64)
        best = int(np.argmin(final_losses))
        steps = np.bincount(demo_of_step, minlength=len(demos))
        mean_expertise = (
            np.bincount(demo_of_step, weights=sigma[best].numpy(), minlength=len(demos)) / steps
        )
        policy = SoftmaxPolicy(
            task.observation_space, standardization, policy_net.member_layers(best), seed
        )
        diagnostics = {
            "mean_expertise": mean_expertise.tolist(),
            "restart_final_losses": final_losses.tolist(),
            "best_restart": best,
            "n_demonstrators": n_demonstrators,
        }
        if named:
            diagnostics["demonstrator_of_demo"] = demonstrator_of_demo.tolist()
        return FitResult(
            policy=policy, weights=np.clip(mean_expertise, 0.0, 1.0), diagnostics=diagnostics
        )
