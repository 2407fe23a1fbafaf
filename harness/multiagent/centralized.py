"""The team as one centralized single-agent MDP, as single-agent corruptions see a joint episode.

Every built-in corruption is written for one agent with a ``Discrete``
action space. To apply one to whole joint demonstrations, the team is viewed
as a single agent that observes everything and picks the joint action:

* Observation: the agents' learner observations (own observation plus
  one-hot identity) concatenated in agent order, shape ``(n * (d + n),)``.
* Action: the joint action as one integer ``a = sum_k a_k * m**k`` for ``m``
  actions per agent (agent 0 the least significant digit), ``Discrete(m**n)``.
* Reward: the team reward. The episode ends when the team's does.

A corruption of this view changes joint demonstrations as a whole, and the
encoding keeps the built-in ones meaningful: the reversal
``a -> m**n - 1 - a`` is every agent's reversal ``a_k -> m - 1 - a_k``, and a
uniformly random joint action is an independent uniform action per agent.

A corruption that corrupts only some agents of a joint demonstration (the
``traitor``) says which in the joint trajectory's per-step ``infos`` under
:data:`CORRUPTED_AGENTS`; without it every agent counts as corrupted.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from imitation.data.types import TrajectoryWithRew

from harness.envs.spec import EnvSpec
from harness.multiagent.sharing import JointEpisode
from harness.policy import Policy

if TYPE_CHECKING:
    from harness.multiagent.spec import MultiAgentEnvSpec

#: ``infos`` key of a joint trajectory listing the indices of its corrupted agents.
CORRUPTED_AGENTS = "corrupted_agents"


def encode_actions(actions: np.ndarray, n_actions: int) -> np.ndarray:
    """Joint actions of per-agent actions ``(..., n_agents)``: ``sum_k a_k * n_actions**k``."""
    actions = np.asarray(actions, dtype=np.int64)
    weights = n_actions ** np.arange(actions.shape[-1], dtype=np.int64)
    return actions @ weights


def decode_actions(joint: np.ndarray, n_agents: int, n_actions: int) -> np.ndarray:
    """Per-agent actions ``(..., n_agents)`` of joint actions; inverts :func:`encode_actions`."""
    joint = np.asarray(joint, dtype=np.int64)
    return (joint[..., None] // n_actions ** np.arange(n_agents, dtype=np.int64)) % n_actions


class CentralizedEnv(gym.Env):
    """The whole team of ``team`` as one agent choosing the joint action.

    Args:
        team: The multi-agent environment (``Discrete`` per-agent actions).
        render_mode: Passed to the parallel environment.

    """

    def __init__(self, team: MultiAgentEnvSpec, render_mode: str | None = None) -> None:
        agent_obs, agent_actions = team.spaces
        self.n_agents = team.n_agents
        self.n_actions = int(agent_actions.n)
        self.observation_space = gym.spaces.Box(
            low=np.tile(agent_obs.low, self.n_agents),
            high=np.tile(agent_obs.high, self.n_agents),
            dtype=agent_obs.dtype,
        )
        self.action_space = gym.spaces.Discrete(self.n_actions**self.n_agents)
        self.render_mode = render_mode
        self._agents = team.agents
        self._identities = np.eye(self.n_agents, dtype=agent_obs.dtype)
        self._env = team.make_parallel_env(render_mode=render_mode)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start a team episode."""
        super().reset(seed=seed)
        observations, _ = self._env.reset(seed=seed, options=options)
        return self._observe(observations), {}

    def step(self, action):
        """Play the joint ``action``; the reward is the team's."""
        actions = decode_actions(np.asarray(action).item(), self.n_agents, self.n_actions)
        observations, rewards, terminations, truncations, _ = self._env.step(
            {a: int(actions[k]) for k, a in enumerate(self._agents)}
        )
        terminated = all(bool(terminations[a]) for a in self._agents)
        truncated = not terminated and any(bool(truncations[a]) for a in self._agents)
        team_reward = float(sum(rewards[a] for a in self._agents))
        return self._observe(observations), team_reward, terminated, truncated, {}

    def render(self):
        """Render the team (the parallel environment's rendering)."""
        return self._env.render()

    def close(self) -> None:
        """Close the parallel environment."""
        self._env.close()

    def _observe(self, observations: dict) -> np.ndarray:
        own = np.stack([np.asarray(observations[a]) for a in self._agents])
        return np.concatenate([own, self._identities], axis=1).reshape(-1)


class JointPolicy(Policy):
    """Every agent following one per-agent policy, as a policy of the centralized view.

    Args:
        policy: The per-agent policy (SB3 convention, learner observations).
        n_agents: Number of agents.
        n_actions: Actions per agent.

    """

    def __init__(self, policy: Policy, n_agents: int, n_actions: int) -> None:
        super().__init__()
        self.policy = policy
        self.n_agents = n_agents
        self.n_actions = n_actions

    def _joint(self, observations: np.ndarray, deterministic: bool) -> np.ndarray:
        per_agent = observations.reshape(len(observations) * self.n_agents, -1)
        actions, _ = self.policy.predict(per_agent, deterministic=deterministic)
        return encode_actions(
            np.asarray(actions).reshape(len(observations), self.n_agents), self.n_actions
        )

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        """Return the joint greedy actions of a batch of centralized observations."""
        return self._joint(observations, True)

    def sample(self, observations: np.ndarray) -> np.ndarray:
        """Return the joint sampled actions of a batch of centralized observations."""
        return self._joint(observations, False)


def load_joint_expert(spec: JointEnvSpec, seed: int) -> JointPolicy:
    """Expert factory of a centralized view: the team's expert for every agent."""
    return JointPolicy(spec.team.load_expert(seed), spec.team.n_agents, int(spec.team.spaces[1].n))


@dataclass(frozen=True)
class JointEnvSpec(EnvSpec):
    """The centralized single-agent view of a multi-agent environment (kind ``"gymnasium"``).

    It shares the team's name (so datasets of the team pass the corruptions'
    environment check) and reference returns (its return is the team return).
    Build it with :func:`centralized_spec`.

    Attributes:
        team: The multi-agent environment it views.

    """

    team: MultiAgentEnvSpec = field(kw_only=True)

    def make_env(self, render_mode: str | None = None) -> gym.Env:
        """Build the centralized environment with the team's horizon as its time limit."""
        env = CentralizedEnv(self.team, render_mode=render_mode)
        return gym.wrappers.TimeLimit(env, max_episode_steps=self.horizon)


def centralized_spec(team: MultiAgentEnvSpec) -> JointEnvSpec:
    """Return the centralized view of ``team``."""
    return JointEnvSpec(
        name=team.name,
        gym_id=team.gym_id,
        horizon=team.horizon,
        description=f"{team.description} (centralized: one agent choosing the joint action)",
        expert="harness.multiagent.centralized:load_joint_expert",
        episode_end=team.episode_end,
        reference_package=team.reference_package,
        team=team,
    )


def joint_trajectory(
    episode: JointEpisode, n_actions: int, corrupted_agents: list[int] | None = None
) -> TrajectoryWithRew:
    """Return ``episode`` as a trajectory of the centralized view.

    Args:
        episode: The joint episode.
        n_actions: Actions per agent.
        corrupted_agents: If given, recorded in every step's info under
            :data:`CORRUPTED_AGENTS`.

    """
    n = len(episode.agents)
    identities = np.broadcast_to(
        np.eye(n, dtype=episode.observations.dtype), (episode.observations.shape[1], n, n)
    )
    observations = np.concatenate([episode.observations.transpose(1, 0, 2), identities], axis=2)
    infos = None
    if corrupted_agents is not None:
        infos = np.array([{CORRUPTED_AGENTS: list(corrupted_agents)} for _ in range(len(episode))])
    return TrajectoryWithRew(
        obs=observations.reshape(len(observations), -1),
        acts=encode_actions(episode.actions.T, n_actions),
        infos=infos,
        terminal=episode.terminal,
        rews=episode.rewards.sum(axis=0),
    )


def split_joint_trajectory(
    trajectory: TrajectoryWithRew, agents: tuple[str, ...], n_actions: int
) -> tuple[JointEpisode, list[int]]:
    """Turn a centralized-view trajectory back into a joint episode.

    The centralized view only has the team reward, so each agent gets an
    equal share of it (the team return is preserved).

    Returns:
        The joint episode, and the agents it marks as corrupted
        (:data:`CORRUPTED_AGENTS` of its infos, else every agent).

    Raises:
        ValueError: An observation's identity blocks are not the agents' one-hot identities.

    """
    n = len(agents)
    obs = np.asarray(trajectory.obs)
    per_agent = obs.reshape(len(obs), n, -1)
    if not np.array_equal(per_agent[:, :, -n:], np.broadcast_to(np.eye(n), (len(obs), n, n))):
        raise ValueError(
            "A centralized trajectory's observations do not hold the agents' one-hot identities "
            f"in agent order ({n} agents, observation shape {obs.shape})."
        )
    rewards = np.asarray(trajectory.rews, dtype=np.float64)
    episode = JointEpisode(
        agents,
        per_agent[:, :, :-n].transpose(1, 0, 2).copy(),
        decode_actions(trajectory.acts, n, n_actions).T.copy(),
        np.tile(rewards / n, (n, 1)),
        bool(trajectory.terminal),
    )
    marked = list(range(n))
    if (
        trajectory.infos is not None
        and len(trajectory.infos)
        and CORRUPTED_AGENTS in trajectory.infos[0]
    ):
        marked = [int(k) for k in trajectory.infos[0][CORRUPTED_AGENTS]]
    return episode, marked
