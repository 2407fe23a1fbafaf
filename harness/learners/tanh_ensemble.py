"""Several tanh networks of the baselines' shape, trained side by side in torch.

BCND trains K policies at once and ILEED runs independent random restarts;
both use networks of the shape every baseline uses (two tanh layers of 100 on
standardized observations, :mod:`harness.learners.policies`). Stacking the K
networks' weights into ``(K, in, out)`` tensors trains them in one batched
matrix product per layer. The members share no parameter and Adam's update is
elementwise, so a step on the summed loss is exactly K separate steps.

Each member is initialized as stable-baselines3 initializes the actor of an
``ActorCriticPolicy`` (orthogonal weights, gain sqrt(2) on hidden layers and
0.01 on the output layer, zero biases), so a member starts where our BC's
policy starts.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import torch
from torch import nn

from harness.learners.policies import Standardization
from harness.learners.transitions import demo_transitions, encode_observations

if TYPE_CHECKING:
    from imitation.data.types import Trajectory

    from harness.task import Task

#: Gains of stable-baselines3's orthogonal initialization of an actor.
HIDDEN_GAIN = math.sqrt(2.0)
OUTPUT_GAIN = 0.01


class TanhEnsemble(nn.Module):
    """K independent MLPs with tanh hidden layers and a linear output layer.

    Args:
        n_members: Number of networks K.
        in_dim: Width of the (standardized) input.
        hidden_sizes: Widths of the tanh layers.
        out_dim: Width of the linear output (action logits, or an embedding).
        generator: Draws the initial weights.

    """

    def __init__(
        self,
        n_members: int,
        in_dim: int,
        hidden_sizes: Sequence[int],
        out_dim: int,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        if n_members < 1:
            raise ValueError(f"an ensemble needs at least one member, got {n_members}.")
        widths = [in_dim, *hidden_sizes, out_dim]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for layer, (fan_in, fan_out) in enumerate(zip(widths[:-1], widths[1:], strict=True)):
            gain = OUTPUT_GAIN if layer == len(widths) - 2 else HIDDEN_GAIN
            weight = torch.empty(n_members, fan_out, fan_in)
            for member in range(n_members):
                nn.init.orthogonal_(weight[member], gain=gain, generator=generator)
            # Stored (K, in, out) so that the forward pass is one batched product.
            self.weights.append(nn.Parameter(weight.transpose(1, 2).contiguous()))
            self.biases.append(nn.Parameter(torch.zeros(n_members, 1, fan_out)))

    @property
    def n_members(self) -> int:
        """Number of networks K."""
        return self.weights[0].shape[0]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Map inputs ``(K, B, in)`` (or ``(B, in)``, shared) to outputs ``(K, B, out)``."""
        h = x if x.dim() == 3 else x.expand(self.n_members, *x.shape)
        last = len(self.weights) - 1
        for layer, (weight, bias) in enumerate(zip(self.weights, self.biases, strict=True)):
            h = torch.baddbmm(bias, h, weight)
            if layer < last:
                h = torch.tanh(h)
        return h

    def member_layers(self, member: int) -> list[tuple[np.ndarray, np.ndarray]]:
        """Return member ``member``'s ``(weight (out, in), bias (out,))`` per layer, as NumPy."""
        return [
            (
                weight[member].detach().T.numpy().astype(np.float64),
                bias[member, 0].detach().numpy().astype(np.float64),
            )
            for weight, bias in zip(self.weights, self.biases, strict=True)
        ]


def log_complement(log_probs: torch.Tensor) -> torch.Tensor:
    """Return ``log(1 - pi)`` elementwise from log-probabilities ``(..., |A|)``.

    ``1 - pi(a|s)`` is the total probability of the other actions, so its log
    is a log-sum-exp over them: exact where ``pi`` rounds to 1 and
    ``log1p(-pi)`` would give ``-inf``.
    """
    n_actions = log_probs.shape[-1]
    others = log_probs.unsqueeze(-2).expand(*log_probs.shape, n_actions)
    mask = torch.eye(n_actions, dtype=torch.bool, device=log_probs.device)
    return torch.logsumexp(others.masked_fill(mask, -math.inf), dim=-1)


def member_batches(
    n_pairs: int, n_members: int, batch_size: int, rng: np.random.Generator
) -> np.ndarray:
    """Draw one batch of pair indices per member, uniformly with replacement: ``(K, B)``."""
    return rng.integers(n_pairs, size=(n_members, batch_size))


def torch_generator(seed: int) -> torch.Generator:
    """Return a CPU generator seeded with ``seed`` (independent of torch's global one)."""
    generator = torch.Generator()
    generator.manual_seed(seed)
    return generator


def standardized_pairs(
    demos: Sequence[Trajectory], task: Task, rng: np.random.Generator
) -> tuple[Standardization, torch.Tensor, torch.Tensor, np.ndarray]:
    """Return every demonstrated pair as the networks see it.

    Returns:
        The standardization (fitted on the demonstrations, as BC's), the
        standardized encoded observations ``(N, d)`` float32, the actions
        ``(N,)``, and the index of the demonstration of each pair ``(N,)``.

    """
    observations, actions = demo_transitions(demos, task, subsample=1, rng=rng)
    standardization = Standardization.fit(observations, task.observation_space)
    x = torch.as_tensor(
        standardization(encode_observations(observations, task.observation_space)),
        dtype=torch.float32,
    )
    demo_of_step = np.repeat(np.arange(len(demos)), [len(t.acts) for t in demos])
    return standardization, x, torch.as_tensor(actions), demo_of_step
