"""The registered description of a multi-agent (PettingZoo parallel API) environment.

A :class:`MultiAgentEnvSpec` is an :class:`~harness.envs.spec.EnvSpec` whose
``kind`` is ``"pettingzoo"``. Learners never see the team: with parameter
sharing they learn one policy for every agent, so the spec presents itself as
a single-agent task whose observation is one agent's observation followed by
the one-hot identity of that agent (:func:`harness.multiagent.sharing.add_agent_id`),
and whose action space is one agent's. The team-level operations (sampling
joint demonstrations, evaluating the team return, applying a corruption to
whole joint demonstrations) are methods of the spec, so the harness's generic
functions dispatch to them on ``spec.kind``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import gymnasium as gym
import numpy as np

from harness.envs.spec import EnvSpec, resolve
from harness.seeding import episode_seeds, policy_seed

if TYPE_CHECKING:  # annotations only: these modules import torch, or this one.
    from pettingzoo import ParallelEnv

    from harness.corruption import Corruption
    from harness.dataset import Demonstrations
    from harness.evaluation import Evaluation
    from harness.multiagent.centralized import JointEnvSpec
    from harness.policy import Policy


@dataclass(frozen=True)
class MultiAgentEnvSpec(EnvSpec):
    """A cooperative multi-agent environment with homogeneous agents.

    Every agent must have the same observation and action space (parameter
    sharing needs it); :attr:`agent_spaces` checks it.

    Attributes:
        gym_id: The PettingZoo environment's id (``"simple_spread_v3"``), shown
            by ``harness list``; :meth:`make_env` does not pass it to
            ``gymnasium.make`` (the single-agent view is built directly).
        parallel_env: ``"module:attr"`` of a factory of the PettingZoo
            ``ParallelEnv``, called as ``factory(render_mode=..., **make_kwargs)``.
            Its episodes must last at least ``horizon`` steps; rollouts stop there.
        adversary: ``"module:attr"`` of a factory ``(spec, seed) -> Policy`` of
            one agent's adversarial policy (what the ``traitor`` corruption
            plays), or ``None`` when the environment has none.

    """

    kind: Literal["gymnasium", "pettingzoo"] = "pettingzoo"
    parallel_env: str = ""
    adversary: str | None = None

    def __post_init__(self) -> None:
        if self.kind != "pettingzoo":
            raise ValueError(f"MultiAgentEnvSpec '{self.name}' must have kind 'pettingzoo'.")
        if not self.parallel_env:
            raise ValueError(
                f"MultiAgentEnvSpec '{self.name}' needs parallel_env, the 'module:attr' "
                "of its PettingZoo parallel environment factory."
            )

    def make_parallel_env(self, render_mode: str | None = None) -> ParallelEnv:
        """Build a fresh PettingZoo parallel environment."""
        return resolve(self.parallel_env)(render_mode=render_mode, **self.make_kwargs)

    @functools.cached_property
    def agents(self) -> tuple[str, ...]:
        """The agents' names in the environment's order (the agent index order)."""
        env = self.make_parallel_env()
        try:
            return tuple(env.possible_agents)
        finally:
            env.close()

    @property
    def n_agents(self) -> int:
        """Number of agents."""
        return len(self.agents)

    @functools.cached_property
    def agent_spaces(self) -> tuple[gym.spaces.Box, gym.spaces.Discrete]:
        """One agent's own observation and action space (without the identity).

        Raises:
            ValueError: The agents' spaces differ, observations are not a
                flat ``Box``, or actions are not ``Discrete`` from 0.

        """
        env = self.make_parallel_env()
        try:
            observation_spaces = [env.observation_space(a) for a in env.possible_agents]
            action_spaces = [env.action_space(a) for a in env.possible_agents]
        finally:
            env.close()
        for agent, obs_space, act_space in zip(
            self.agents, observation_spaces, action_spaces, strict=True
        ):
            if obs_space != observation_spaces[0] or act_space != action_spaces[0]:
                raise ValueError(
                    f"Environment '{self.name}': agent '{agent}' has spaces {obs_space}, "
                    f"{act_space} but '{self.agents[0]}' has {observation_spaces[0]}, "
                    f"{action_spaces[0]}; parameter sharing needs identical spaces."
                )
        space, action_space = observation_spaces[0], action_spaces[0]
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise ValueError(
                f"Environment '{self.name}': parameter sharing needs flat Box observations, "
                f"got {space}."
            )
        if not isinstance(action_space, gym.spaces.Discrete) or int(action_space.start) != 0:
            raise ValueError(
                f"Environment '{self.name}': multi-agent specs need Discrete actions from 0, "
                f"got {action_space}."
            )
        return space, action_space

    @functools.cached_property
    def spaces(self) -> tuple[gym.spaces.Box, gym.spaces.Discrete]:
        """The learner's spaces: one agent's observation plus its one-hot id, and its actions."""
        space, action_space = self.agent_spaces
        n = self.n_agents
        with_id = gym.spaces.Box(
            low=np.concatenate([space.low, np.zeros(n, dtype=space.dtype)]),
            high=np.concatenate([space.high, np.ones(n, dtype=space.dtype)]),
            dtype=space.dtype,
        )
        return with_id, action_space

    @functools.cached_property
    def centralized(self) -> JointEnvSpec:
        """The team as one agent choosing the joint action (how corruptions see it)."""
        from harness.multiagent.centralized import centralized_spec

        return centralized_spec(self)

    def make_env(self, render_mode: str | None = None) -> gym.Env:
        """Build the single-agent view: one agent learns while its teammates follow the expert.

        See :class:`harness.multiagent.agent_view.AgentView`.
        """
        from harness.multiagent.agent_view import AgentView

        env = AgentView(self, self.load_expert(seed=0), render_mode=render_mode)
        return gym.wrappers.TimeLimit(env, max_episode_steps=self.horizon)

    def load_adversary(self, seed: int = 0) -> Policy:
        """Return one agent's adversarial policy (SB3 ``predict`` convention), seeded.

        Raises:
            ValueError: The environment declares no adversary.

        """
        if self.adversary is None:
            raise ValueError(f"Environment '{self.name}' declares no adversarial policy.")
        return resolve(self.adversary)(self, seed)

    def generate(self, n: int, *, seed: int, deterministic: bool | None = None) -> Demonstrations:
        """Sample ``n`` joint expert demonstrations as per-agent trajectories.

        Seeded like :func:`harness.demos.generate`: joint episode ``i`` starts
        from ``reset(seed=episode_seeds(seed, n)[i])`` and the expert is
        ``load_expert(policy_seed(seed))``, shared by every agent.

        Args:
            n: Number of joint episodes; the dataset holds ``n * n_agents`` trajectories.
            seed: Seed of the expert's sampling and of the environment's resets.
            deterministic: Greedy expert actions instead of sampled ones
                (``None``: as :attr:`greedy_demonstrations` says).

        Returns:
            The per-agent dataset, with the team layout in ``info["team"]``.

        """
        from harness.multiagent.rollout import rollout_joint
        from harness.multiagent.sharing import to_demonstrations

        if n < 1:
            raise ValueError(f"Need at least one demonstration, got n={n}.")
        if deterministic is None:
            deterministic = self.greedy_demonstrations
        expert = self.load_expert(policy_seed(seed))
        seeds = episode_seeds(seed, n)
        episodes = rollout_joint(
            self, [[expert] * self.n_agents] * n, seeds, deterministic=deterministic
        )
        return to_demonstrations(
            episodes,
            env=self.name,
            seed=seed,
            episode_seeds=seeds,
            info={"policy": "expert", "deterministic": deterministic},
        )

    def evaluate(
        self, policy: Policy, *, episodes: int, seed: int, deterministic: bool = True
    ) -> Evaluation:
        """Run ``policy`` for every agent and return the team returns.

        See :func:`harness.multiagent.evaluation.evaluate_team`.
        """
        from harness.multiagent.evaluation import evaluate_team

        return evaluate_team(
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
        """Apply ``corruption`` to ``count`` whole joint demonstrations.

        See :func:`harness.multiagent.joint_corruption.corrupt_jointly`.
        """
        from harness.multiagent.joint_corruption import corrupt_jointly

        return corrupt_jointly(corruption, demos, self, count, seed=seed, replace=replace)
