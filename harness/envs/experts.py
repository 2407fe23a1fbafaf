"""Loading the trained experts of the classic-control and Box2D environments, and checking them.

Each expert is a stable-baselines3 agent (PPO, or sb3-contrib's TRPO like the
paper's experts) with a stochastic categorical policy, or for Box actions a SAC
(stable-baselines3) or TQC (sb3-contrib) agent with a tanh-squashed Gaussian
policy, a PPO agent with a Gaussian one, or an sb3-contrib ARS agent with a
deterministic linear policy, trained by its recipe
(:mod:`harness.envs.expert_training`). This module loads them: the trained
files ship as package data in ``harness/envs/experts/``:

* ``<env>.zip``: the agent, as ``model.save`` wrote it;
* ``<env>.json``: the record of the run: the recipe as used, library
  versions, training wall time, the greedy and sampled 100-episode returns
  measured right after training, and the observation-normalization
  statistics when the recipe normalizes observations (``VecNormalize``; the
  agent only ever sees normalized observations, so the expert applies them).

Users and CI load these files and never retrain. ``harness expert train ENV``
retrains one and overwrites its files; ``harness expert check`` holds each
expert's greedy 100-episode mean to its bar (:data:`BARS`).

The expert's randomness: :meth:`SB3Expert.predict` with ``deterministic=False``
samples from the policy's action distribution with the expert's own NumPy
generator (categorical policies, the squashed Gaussians of SAC and TQC and the
Gaussians of actor-critic agents such as PPO, with or without gSDE; an
unsquashed Gaussian's sample is clipped to the action bounds, as
stable-baselines3's ``predict`` clips it), or with torch's generator reseeded
from it inside ``fork_rng`` (other distributions; ARS's linear policy has no
noise, so its sampled actions are its greedy ones). The same seed therefore
gives the same actions, whatever else the process does with global random
state. Greedy actions are stable-baselines3's deterministic ones: the most
probable action of a categorical policy, the (squashed or clipped) mean of a
Gaussian one.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from harness.policy import Policy

if TYPE_CHECKING:  # SB3 imports torch; keep catalog imports light.
    from stable_baselines3.common.base_class import BaseAlgorithm

    from harness.envs.spec import EnvSpec

#: Bar of ``harness expert check``: the least greedy mean return over 100 episodes.
#: The fixed-horizon twins keep their twin's bar: the absorbing state pays 0, so
#: an episode's return is the twin's (measured: -106.67 and -80.30 on 100 seed-0
#: episodes of either MountainCar and either Acrobot), and CartPole's 500 steps
#: upright still earn 500.
BARS: Mapping[str, float] = {
    "gridworld": -8.0,
    "cartpole": 475.0,
    "mountaincar": -110.0,
    "acrobot": -90.0,
    "lunarlander": 200.0,
    "seals-cartpole": 475.0,
    "seals-mountaincar": -110.0,
    "seals-acrobot": -90.0,
    "pendulum": -200.0,
    "mountaincar-continuous": 90.0,
    "lunarlander-continuous": 200.0,
    "hopper": 2500.0,
}

#: Environments that load another environment's trained expert: the fixed-horizon
#: twins, whose observation shape, action space, dynamics and initial states are
#: their twin's. (The absorbing steps after the goal ignore the actions; seals'
#: CartPole only wraps the pole angle and widens the declared bounds, past
#: where an upright pole goes.)
SHARED_EXPERTS: Mapping[str, str] = {
    "seals-cartpole": "cartpole",
    "seals-mountaincar": "mountaincar",
    "seals-acrobot": "acrobot",
}

Algorithm = Literal["ppo", "trpo", "sac", "tqc", "ars"]


EXPERTS_PACKAGE = "harness.envs"
EXPERTS_FOLDER = "experts"


@dataclass(frozen=True)
class ObsNormalization:
    """The observation normalization of ``VecNormalize``, frozen at the end of training.

    Attributes:
        mean: Running mean of the observations.
        var: Running variance of the observations.
        clip: Normalized observations are clipped to ``[-clip, clip]``.
        epsilon: Added to the variance before the square root.

    """

    mean: np.ndarray
    var: np.ndarray
    clip: float = 10.0
    epsilon: float = 1e-8

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        """Normalize a batch of observations exactly as ``VecNormalize`` did."""
        z = (np.asarray(observations, dtype=np.float64) - self.mean) / np.sqrt(
            self.var + self.epsilon
        )
        return np.clip(z, -self.clip, self.clip).astype(np.float32)

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-serializable record."""
        return {
            "mean": self.mean.tolist(),
            "var": self.var.tolist(),
            "clip": self.clip,
            "epsilon": self.epsilon,
        }

    @classmethod
    def from_json(cls, record: Mapping[str, Any]) -> ObsNormalization:
        """Inverse of :meth:`to_json`."""
        return cls(
            np.asarray(record["mean"], dtype=np.float64),
            np.asarray(record["var"], dtype=np.float64),
            float(record["clip"]),
            float(record["epsilon"]),
        )


class SB3Expert(Policy):
    """A trained stable-baselines3 agent as a seeded :class:`~harness.policy.Policy`.

    Args:
        model: The trained agent.
        normalization: Observation normalization the agent was trained under.
        seed: Seed of the stochastic action sampling.

    """

    def __init__(
        self, model: BaseAlgorithm, normalization: ObsNormalization | None, seed: int = 0
    ) -> None:
        super().__init__(seed=seed, observation_shape=model.observation_space.shape)
        self.model = model
        self.normalization = normalization

    def _normalized(self, observations: np.ndarray) -> np.ndarray:
        obs = np.asarray(observations)
        return obs if self.normalization is None else self.normalization(obs)

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        """Return the agent's greedy actions (most probable, or the squashed Gaussian mean)."""
        obs = self._normalized(observations)
        logits = self._categorical_logits(obs)
        if logits is None:
            return self.model.predict(obs, deterministic=True)[0]
        return logits.argmax(axis=1)

    def sample(self, observations: np.ndarray) -> np.ndarray:
        """Return actions sampled from the agent's policy with the expert's generator."""
        obs = self._normalized(observations)
        logits = self._categorical_logits(obs)
        if logits is None:
            gaussian = self._squashed_gaussian(obs)
            if gaussian is not None:
                return self._sample_squashed(*gaussian)
            gaussian = self._actor_critic_gaussian(obs)
            if gaussian is not None:
                return self._sample_clipped(*gaussian)
            return self._sample_generic(obs)
        # Inverse-CDF sampling of softmax(logits) on the unnormalized CDF:
        # harness.policy.sample_actions normalizes first, which rounds
        # differently and would change the committed demonstrations and results.
        weights = np.exp(logits - logits.max(axis=1, keepdims=True))
        cdf = weights.cumsum(axis=1)
        u = self.rng.random((len(cdf), 1)) * cdf[:, -1:]
        return np.minimum((cdf <= u).sum(axis=1), cdf.shape[1] - 1)

    def _categorical_logits(self, obs: np.ndarray) -> np.ndarray | None:
        """Return the action logits of an actor-critic categorical policy, else ``None``.

        The same computation as ``ActorCriticPolicy.get_distribution`` without
        building torch distribution objects, which dominate the cost per step.
        """
        import torch
        from stable_baselines3.common.distributions import CategoricalDistribution
        from stable_baselines3.common.policies import ActorCriticPolicy

        policy = self.model.policy
        if not (
            isinstance(policy, ActorCriticPolicy)
            and isinstance(policy.action_dist, CategoricalDistribution)
        ):
            return None
        with torch.no_grad():
            latent = self._actor_latent(obs)
            return policy.action_net(latent).numpy().astype(np.float64)

    def _actor_latent(self, obs: np.ndarray) -> Any:
        """Return an actor-critic policy's actor latent of ``obs`` (a torch tensor)."""
        import torch
        from stable_baselines3.common.preprocessing import preprocess_obs

        policy, space = self.model.policy, self.model.observation_space
        batch = torch.as_tensor(obs.reshape(-1, *space.shape))
        x = preprocess_obs(batch, space, normalize_images=policy.normalize_images)
        return policy.mlp_extractor.forward_actor(policy.pi_features_extractor(x))

    def _squashed_gaussian(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Return the pre-squash mean and deviation of a SAC or TQC actor, else ``None``.

        With gSDE the exploration noise is ``latent · E`` with ``E ~ N(0, std²)``,
        so each action's marginal is a Gaussian of variance ``latent² · std²``;
        sampling it per step (rather than holding one ``E`` for many steps, as
        gSDE does while training) gives the policy's own action distribution.
        """
        import torch
        from stable_baselines3.common.preprocessing import preprocess_obs

        # SAC's and TQC's actors (two classes, one interface) always squash with tanh.
        actor = getattr(self.model, "actor", None)
        if not hasattr(actor, "get_action_dist_params"):
            return None
        space = self.model.observation_space
        batch = torch.as_tensor(obs.reshape(-1, *space.shape))
        with torch.no_grad():
            mean, log_std, kwargs = actor.get_action_dist_params(
                preprocess_obs(batch, space, normalize_images=actor.normalize_images)
            )
            normal = actor.action_dist.proba_distribution(mean, log_std, **kwargs).distribution
            return (
                normal.mean.numpy().astype(np.float64),
                normal.stddev.numpy().astype(np.float64),
            )

    def _actor_critic_gaussian(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Return the per-step mean and deviation of an actor-critic Gaussian policy, else ``None``.

        Plain diagonal Gaussians (PPO's default) and gSDE's state-dependent
        ones; as for SAC, a gSDE action's marginal is the Gaussian of variance
        ``latent² · std²``, sampled afresh each step. A policy that squashes
        its output is left to the generic sampler.
        """
        import torch
        from stable_baselines3.common.distributions import (
            DiagGaussianDistribution,
            StateDependentNoiseDistribution,
        )
        from stable_baselines3.common.policies import ActorCriticPolicy

        policy = self.model.policy
        if not isinstance(policy, ActorCriticPolicy) or policy.squash_output:
            return None
        dist = policy.action_dist
        if not isinstance(dist, (DiagGaussianDistribution, StateDependentNoiseDistribution)):
            return None
        with torch.no_grad():
            latent = self._actor_latent(obs)
            mean = policy.action_net(latent)
            if isinstance(dist, StateDependentNoiseDistribution):
                normal = dist.proba_distribution(mean, policy.log_std, latent).distribution
            else:
                normal = dist.proba_distribution(mean, policy.log_std).distribution
            return (
                normal.mean.numpy().astype(np.float64),
                normal.stddev.numpy().astype(np.float64),
            )

    def _sample_clipped(self, mean: np.ndarray, std: np.ndarray) -> np.ndarray:
        space = self.model.action_space
        actions = mean + std * self.rng.standard_normal(mean.shape)
        return np.clip(actions, space.low, space.high).astype(space.dtype)

    def _sample_squashed(self, mean: np.ndarray, std: np.ndarray) -> np.ndarray:
        space = self.model.action_space
        squashed = np.tanh(mean + std * self.rng.standard_normal(mean.shape))
        # SB3's unscale_action: the tanh's [-1, 1] onto the Box bounds.
        actions = space.low + 0.5 * (squashed + 1.0) * (space.high - space.low)
        return actions.astype(space.dtype)

    def _sample_generic(self, obs: np.ndarray) -> np.ndarray:
        import torch

        torch_seed = int(self.rng.integers(2**63))
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(torch_seed)
            return self.model.predict(obs, deterministic=False)[0]


def algorithm_class(algo: Algorithm) -> type[BaseAlgorithm]:
    """Return the stable-baselines3 (or sb3-contrib) class of ``algo``."""
    if algo == "ppo":
        from stable_baselines3 import PPO

        return PPO
    if algo == "trpo":
        from sb3_contrib import TRPO

        return TRPO
    if algo == "sac":
        from stable_baselines3 import SAC

        return SAC
    if algo == "tqc":
        from sb3_contrib import TQC

        return TQC
    if algo == "ars":
        from sb3_contrib import ARS

        return ARS
    raise ValueError(
        f"Unknown expert algorithm {algo!r}; expected 'ppo', 'trpo', 'sac', 'tqc' or 'ars'."
    )


def expert_paths(name: str, folder: Path | None = None) -> tuple[Path, Path]:
    """Return the ``(model zip, run record json)`` paths of expert ``name``.

    Args:
        name: Registry name of the environment.
        folder: Folder holding the files; the package data folder by default.

    """
    if folder is None:
        folder = Path(str(resources.files(EXPERTS_PACKAGE).joinpath(EXPERTS_FOLDER)))
    return folder / f"{name}.zip", folder / f"{name}.json"


@functools.cache
def load_model(zip_path: str, algo: Algorithm) -> BaseAlgorithm:
    """Load a shipped expert's agent (package data, never a user's file), once per path."""
    # Schedules are pickled closures; loading only needs `predict`, so they are
    # replaced by constants (this also avoids cross-Python unpickling warnings).
    custom_objects = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": 0.0}
    return algorithm_class(algo).load(zip_path, device="cpu", custom_objects=custom_objects)


def read_record(name: str, folder: Path | None = None) -> dict[str, Any]:
    """Return the run record of expert ``name`` (see the module docstring).

    Raises:
        FileNotFoundError: No trained expert of that name is stored.

    """
    zip_path, record_path = expert_paths(name, folder)
    if not zip_path.is_file() or not record_path.is_file():
        raise FileNotFoundError(
            f"No trained expert for '{name}' in {zip_path.parent}; "
            f"train one with `harness expert train {name}`."
        )
    return json.loads(record_path.read_text())


def load_trained(name: str, seed: int = 0, folder: Path | None = None) -> SB3Expert:
    """Load the stored expert of environment ``name``, seeded.

    Args:
        name: Registry name of the environment.
        seed: Seed of the expert's stochastic action sampling.
        folder: Folder holding the files; the package data folder by default.

    """
    record = read_record(name, folder)
    zip_path, _ = expert_paths(name, folder)
    model = load_model(str(zip_path), record["recipe"]["algo"])
    norm = record.get("obs_normalization")
    return SB3Expert(model, None if norm is None else ObsNormalization.from_json(norm), seed)


def load_expert(spec: EnvSpec, seed: int) -> SB3Expert:
    """Expert factory of the trained environments' catalog entries (see :data:`SHARED_EXPERTS`)."""
    return load_trained(SHARED_EXPERTS.get(spec.name, spec.name), seed)


def evaluate_expert(
    spec: EnvSpec, expert: Any, *, episodes: int = 100, seed: int = 0
) -> dict[str, Any]:
    """Return the greedy and the sampled mean returns (and deviations) of ``expert``.

    Args:
        spec: The environment.
        expert: The expert policy.
        episodes: Episodes of each evaluation.
        seed: Seed of the environment resets.

    """
    from harness.evaluation import evaluate

    result: dict[str, Any] = {"episodes": episodes, "seed": seed}
    for mode, deterministic in (("greedy", True), ("sampled", False)):
        returns = evaluate(
            expert, spec, episodes=episodes, seed=seed, deterministic=deterministic
        ).returns
        result[f"{mode}_mean"] = round(float(returns.mean()), 3)
        result[f"{mode}_std"] = round(float(returns.std()), 3)
    return result
