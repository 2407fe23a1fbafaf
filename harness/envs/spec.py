"""The registered description of a benchmark environment.

An environment plugin registers an :class:`EnvSpec` instance in the
entry-point group ``harness.envs``. The spec knows how to build the
Gymnasium environment, where its expert comes from, which feature map linear
learners use by default, and the reference returns that normalize scores:
``(R - R_random) / (R_expert - R_random)``.
"""

from __future__ import annotations

import functools
import importlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from typing import TYPE_CHECKING, Any, Literal

import gymnasium as gym

from harness.demos.sampling import expert_demonstrations
from harness.evaluation import Evaluation, evaluate_single_agent
from harness.features import FeatureMap
from harness.task import EpisodeEnd, Task

if TYPE_CHECKING:
    from harness.corruption import Corruption
    from harness.dataset import Demonstrations
    from harness.policy import Policy

#: Package data file holding the measured reference returns of every built-in env.
REFERENCES_FILE = "references.json"


@dataclass(frozen=True)
class ReferenceReturns:
    """Mean episode returns of a uniform random policy and of the expert.

    Attributes:
        random: Mean return of the uniform random policy.
        expert: Mean return of the expert (greedy, as learners are evaluated).
        episodes: Episodes each mean was measured over.
        seed: Seed of the measurement.
        random_std: Standard deviation of the random policy's returns.
        expert_std: Standard deviation of the expert's returns.

    """

    random: float
    expert: float
    episodes: int
    seed: int
    random_std: float = 0.0
    expert_std: float = 0.0

    def normalize(self, value: float) -> float:
        """Map ``value`` so that random scores 0 and the expert scores 1."""
        return (value - self.random) / (self.expert - self.random)


def resolve(reference: str) -> Any:
    """Import ``"package.module:attr"`` and return the attribute."""
    module, _, attr = reference.partition(":")
    obj: Any = importlib.import_module(module)
    for part in attr.split(".") if attr else []:
        obj = getattr(obj, part)
    return obj


@dataclass(frozen=True)
class EnvSpec:
    """A benchmark environment as the registry knows it.

    Attributes:
        name: Registry name; must equal the entry point's name.
        gym_id: Gymnasium id given to ``gymnasium.make`` (``"module:Id"`` works
            for environments registered by a module on import).
        horizon: Episode step limit (the ``TimeLimit`` applied).
        description: One line for ``harness list``.
        expert: ``"module:attr"`` of a factory ``(spec, seed) -> Policy``
            giving the expert; resolved only when an expert is needed.
        features: Default state feature map for linear learners (unfitted).
        episode_end: What ends an episode before the horizon.
        kind: ``"gymnasium"`` for single-agent environments; multi-agent
            specs subclass this one with their own kind (shown by ``harness list``;
            what differs is in the subclass's methods, never switched on).
        make_kwargs: Extra keyword arguments of ``gymnasium.make``.
        reference_package: Package whose data file ``references.json`` holds
            this environment's :class:`ReferenceReturns`.
        greedy_demonstrations: Whether the expert demonstrates with its greedy
            actions rather than samples of its policy: for an expert whose
            exploration noise costs much of its return, so that the clean
            demonstrations show the task done well.

    """

    name: str
    gym_id: str
    horizon: int
    description: str
    expert: str
    features: FeatureMap | None = None
    episode_end: EpisodeEnd = "horizon"
    kind: Literal["gymnasium", "pettingzoo"] = "gymnasium"
    make_kwargs: Mapping[str, Any] = field(default_factory=dict)
    reference_package: str = "harness.envs"
    greedy_demonstrations: bool = False

    def make_env(self, render_mode: str | None = None) -> gym.Env:
        """Build a fresh environment with the horizon as its time limit."""
        return gym.make(
            self.gym_id, max_episode_steps=self.horizon, render_mode=render_mode, **self.make_kwargs
        )

    @functools.cached_property
    def spaces(self) -> tuple[gym.Space, gym.Space]:
        """The observation and action spaces (built once from a throwaway env)."""
        env = self.make_env()
        try:
            return env.observation_space, env.action_space
        finally:
            env.close()

    def task(self, env_step_budget: int = 0) -> Task:
        """Return the learner's view of this environment.

        Args:
            env_step_budget: Most environment steps an interactive learner may take.

        """
        observation_space, action_space = self.spaces
        return Task(
            env=self.name,
            observation_space=observation_space,
            action_space=action_space,
            horizon=self.horizon,
            features=self.features,
            env_step_budget=env_step_budget,
            make_env=self.make_env,
            episode_end=self.episode_end,
        )

    def load_expert(self, seed: int = 0) -> Any:
        """Return the expert policy (SB3 ``predict`` convention), seeded."""
        return resolve(self.expert)(self, seed)

    def generate(self, n: int, *, seed: int, deterministic: bool | None = None) -> Demonstrations:
        """Sample ``n`` expert demonstrations (see :func:`harness.demos.generate`).

        A single agent's expert episodes by default
        (:func:`harness.demos.sampling.expert_demonstrations`); greedy or
        sampled actions as ``deterministic`` says, else as
        :attr:`greedy_demonstrations` says.
        """
        if deterministic is None:
            deterministic = self.greedy_demonstrations
        return expert_demonstrations(self, n, seed=seed, deterministic=deterministic)

    def evaluate(
        self, policy: Policy, *, episodes: int, seed: int, deterministic: bool = True
    ) -> Evaluation:
        """Return the returns of ``policy`` (see :func:`harness.evaluation.evaluate`).

        One agent in :meth:`make_env` by default
        (:func:`harness.evaluation.evaluate_single_agent`).
        """
        return evaluate_single_agent(
            policy, self, episodes=episodes, seed=seed, deterministic=deterministic
        )

    def corrupt(
        self,
        corruption: Corruption,
        demos: Demonstrations,
        count: int,
        *,
        seed: int,
        replace: bool = False,
    ) -> Demonstrations:
        """Apply ``corruption`` (see :meth:`harness.Corruption.apply`).

        To single-agent trajectories by default
        (:meth:`harness.Corruption.apply_to_trajectories`).
        """
        return corruption.apply_to_trajectories(demos, self, count, seed=seed, replace=replace)

    @property
    def reference(self) -> ReferenceReturns | None:
        """The measured reference returns, or ``None`` if none are stored yet."""
        table = _reference_table(self.reference_package)
        entry = table.get(self.name)
        return None if entry is None else ReferenceReturns(**entry)


@functools.cache
def _reference_table(package: str) -> dict[str, dict[str, Any]]:
    path = resources.files(package).joinpath(REFERENCES_FILE)
    if not path.is_file():
        return {}
    return json.loads(path.read_text())


def validate_env_spec(obj: Any) -> None:
    """Registry check: an entry point of ``harness.envs`` is an EnvSpec."""
    if not isinstance(obj, EnvSpec):
        raise TypeError(f"expected a harness.envs.EnvSpec instance, got {obj!r}")
