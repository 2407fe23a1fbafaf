"""The policy every baseline learns: a softmax over actions from a small tanh network.

Ho et al. (2016), whose settings the RM-ENT paper reuses, give BC, FEM and
GTAL the same policy: observations standardized with the expert data's mean
and standard deviation (fixed, never updated), two hidden layers of 100 tanh
units, and a softmax over the discrete actions. For a ``Box`` action space
the same network gives the mean of a diagonal Gaussian with a learned,
state-independent log standard deviation (stable-baselines3's
``DiagGaussianDistribution``, as Ho et al. use for MuJoCo), and actions are
clipped to the bounds when played, as SB3's ``predict`` clips them
(:class:`GaussianPolicy`).

Training uses a stable-baselines3 ``ActorCriticPolicy`` built with
:func:`actor_critic_kwargs` (imitation's BC and the TRPO/PPO inner loop both
need one). The fitted actor is then copied into a :class:`SoftmaxPolicy`: a
NumPy network that is small to pickle, fast on one CPU core and samples from
its own seeded generator (:class:`GaussianPolicy` for Box actions).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from harness.learners.transitions import encode_observations
from harness.policy import BoxPolicy, Policy


@dataclass(frozen=True)
class Standardization:
    """Fixed per-dimension statistics of encoded observations.

    Attributes:
        mean: Mean of each encoded dimension, shape ``(d,)``.
        std: Standard deviation of each dimension, shape ``(d,)``; constant
            dimensions get 1 so that they are centred but not blown up.

    """

    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def fit(cls, observations: np.ndarray, space: gym.Space) -> Standardization:
        """Measure the statistics of ``observations`` (raw, as the env emits them)."""
        x = encode_observations(observations, space)
        std = x.std(axis=0)
        return cls(x.mean(axis=0), np.where(std < 1e-8, 1.0, std))

    def __call__(self, encoded: np.ndarray) -> np.ndarray:
        """Standardize encoded observations ``(N, d)``."""
        return (encoded - self.mean) / self.std


class StandardizingExtractor(BaseFeaturesExtractor):
    """SB3 features extractor: flatten and standardize with fixed statistics.

    Args:
        observation_space: The environment's observation space.
        mean: Per-dimension mean of the encoded observations.
        std: Per-dimension standard deviation (already guarded against 0).

    """

    def __init__(self, observation_space: gym.Space, mean: Sequence[float], std: Sequence[float]):
        super().__init__(observation_space, features_dim=len(mean))
        # Buffers, not parameters: the standardization is part of the policy but never trained.
        self.register_buffer("mean", torch.as_tensor(np.asarray(mean), dtype=torch.float32))
        self.register_buffer("std", torch.as_tensor(np.asarray(std), dtype=torch.float32))

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """Return the standardized, flattened observations."""
        return (observations.flatten(start_dim=1) - self.mean) / self.std


def actor_critic_kwargs(
    standardization: Standardization,
    hidden_sizes: Sequence[int],
    value_hidden_sizes: Sequence[int] = (),
) -> dict[str, Any]:
    """Return ``policy_kwargs`` for an SB3 ``ActorCriticPolicy`` of the paper's shape.

    Args:
        standardization: Statistics of the expert observations.
        hidden_sizes: Widths of the actor's tanh layers (the paper: 100, 100).
        value_hidden_sizes: Widths of the critic's tanh layers (empty: linear).

    """
    return {
        "net_arch": {"pi": list(hidden_sizes), "vf": list(value_hidden_sizes)},
        "activation_fn": nn.Tanh,
        "features_extractor_class": StandardizingExtractor,
        "features_extractor_kwargs": {
            "mean": standardization.mean.tolist(),
            "std": standardization.std.tolist(),
        },
    }


def make_actor_critic(
    observation_space: gym.Space,
    action_space: gym.Space,
    standardization: Standardization,
    hidden_sizes: Sequence[int],
) -> ActorCriticPolicy:
    """Build the paper's policy as an SB3 ``ActorCriticPolicy`` (for imitation's BC).

    The critic is unused by BC, so it is a single linear layer.
    """
    return ActorCriticPolicy(
        observation_space,
        action_space,
        # BC trains with its own optimizer; this schedule only feeds the unused one.
        lr_schedule=lambda _: 0.0,
        **actor_critic_kwargs(standardization, hidden_sizes),
    )


class SoftmaxPolicy(Policy):
    """A fitted softmax policy in NumPy (``predict`` from :class:`harness.policy.Policy`).

    Args:
        observation_space: Observation space the policy acts in.
        standardization: Statistics applied to encoded observations.
        layers: ``(weight (out, in), bias (out,))`` of each linear layer; tanh
            follows every layer but the last, which gives the action logits.
        seed: Seed of the generator that samples stochastic actions.

    """

    def __init__(
        self,
        observation_space: gym.Space,
        standardization: Standardization,
        layers: Sequence[tuple[np.ndarray, np.ndarray]],
        seed: int,
    ) -> None:
        super().__init__(seed=seed, observation_shape=observation_space.shape)
        self.observation_space = observation_space
        self.standardization = standardization
        self.layers = [(np.asarray(w, np.float64), np.asarray(b, np.float64)) for w, b in layers]

    @classmethod
    def from_actor_critic(
        cls, policy: ActorCriticPolicy, standardization: Standardization, seed: int
    ) -> SoftmaxPolicy:
        """Copy the actor of an SB3 policy built with :func:`actor_critic_kwargs`."""
        return cls(policy.observation_space, standardization, _actor_layers(policy), seed)

    @property
    def n_actions(self) -> int:
        """Number of discrete actions."""
        return len(self.layers[-1][1])

    def action_probabilities(self, observations: np.ndarray) -> np.ndarray:
        """Return ``pi(a | s)`` for a batch of raw observations, shape ``(N, |A|)``."""
        logits = _network_output(
            self.layers, self.standardization, self.observation_space, observations
        )
        logits -= logits.max(axis=1, keepdims=True)
        probs = np.exp(logits)
        return probs / probs.sum(axis=1, keepdims=True)


def _network_output(
    layers: Sequence[tuple[np.ndarray, np.ndarray]],
    standardization: Standardization,
    observation_space: gym.Space,
    observations: np.ndarray,
) -> np.ndarray:
    """Return the last linear layer's output of the tanh network, shape ``(N, out)``."""
    h = standardization(encode_observations(observations, observation_space))
    for weight, bias in layers[:-1]:
        h = np.tanh(h @ weight.T + bias)
    weight, bias = layers[-1]
    return h @ weight.T + bias


def _actor_layers(policy: ActorCriticPolicy) -> list[tuple[np.ndarray, np.ndarray]]:
    modules = [*policy.mlp_extractor.policy_net, policy.action_net]
    linears = [m for m in modules if isinstance(m, nn.Linear)]
    return [(m.weight.detach().numpy(), m.bias.detach().numpy()) for m in linears]


class GaussianPolicy(BoxPolicy):
    """A fitted diagonal-Gaussian policy over a ``Box`` action space, in NumPy.

    The network gives the mean; the log standard deviation is one learned
    vector. Greedy actions are the mean, sampled ones the mean plus Gaussian
    noise from the policy's own generator; :class:`~harness.policy.BoxPolicy`
    clips both to the bounds.

    Args:
        observation_space: Observation space the policy acts in.
        action_space: The flat, bounded ``Box`` of the actions.
        standardization: Statistics applied to encoded observations.
        layers: ``(weight (out, in), bias (out,))`` of each linear layer; tanh
            follows every layer but the last, which gives the mean.
        log_std: Log standard deviation of each action dimension, shape ``(d,)``.
        seed: Seed of the generator that samples stochastic actions.

    """

    def __init__(
        self,
        observation_space: gym.Space,
        action_space: gym.spaces.Box,
        standardization: Standardization,
        layers: Sequence[tuple[np.ndarray, np.ndarray]],
        log_std: np.ndarray,
        seed: int,
    ) -> None:
        super().__init__(
            action_space.low,
            action_space.high,
            seed=seed,
            observation_shape=observation_space.shape,
        )
        self.observation_space = observation_space
        self.action_space = action_space
        self.standardization = standardization
        self.layers = [(np.asarray(w, np.float64), np.asarray(b, np.float64)) for w, b in layers]
        self.log_std = np.asarray(log_std, dtype=np.float64)

    @classmethod
    def from_actor_critic(
        cls, policy: ActorCriticPolicy, standardization: Standardization, seed: int
    ) -> GaussianPolicy:
        """Copy the actor and the log-std of an SB3 Gaussian policy (same shape)."""
        log_std = policy.log_std.detach().numpy()
        return cls(
            policy.observation_space,
            policy.action_space,
            standardization,
            _actor_layers(policy),
            log_std,
            seed,
        )

    def mean_action(self, observations: np.ndarray) -> np.ndarray:
        """Return the (unclipped) mean action of a batch of raw observations, shape ``(N, d)``."""
        return _network_output(
            self.layers, self.standardization, self.observation_space, observations
        )

    def draw_action(self, observations: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return the mean plus Gaussian noise of the learned scale, drawn with ``rng``."""
        mean = self.mean_action(observations)
        return mean + rng.standard_normal(mean.shape) * np.exp(self.log_std)


def fitted_policy(
    policy: ActorCriticPolicy, standardization: Standardization, seed: int
) -> SoftmaxPolicy | GaussianPolicy:
    """Copy an SB3 policy into the NumPy policy of its action space (softmax or Gaussian)."""
    if isinstance(policy.action_space, gym.spaces.Box):
        return GaussianPolicy.from_actor_critic(policy, standardization, seed)
    return SoftmaxPolicy.from_actor_critic(policy, standardization, seed)
