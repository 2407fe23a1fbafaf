"""Joint episodes and their per-agent view with parameter sharing.

A multi-agent demonstration is a :class:`JointEpisode`: every agent's
observations, actions and rewards over one episode. Learners fit one policy
shared by all agents, so each joint episode becomes ``n_agents`` single-agent
imitation trajectories whose observations carry the agent's one-hot identity
(:func:`add_agent_id`). The per-agent dataset is what the harness stores,
corrupts and gives to learners; its ``info["team"]`` (a :class:`TeamLayout`)
records which trajectory is which agent of which joint episode, so the joint
episodes can be rebuilt (:func:`joint_episodes`).

The layout is stored as ``{"agents": [names], "episode": [e_i], "agent": [k_i]}``
with one ``episode``/``agent`` entry per trajectory ``i``: trajectory ``i`` is
agent ``k_i`` of joint episode ``e_i``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from imitation.data.types import TrajectoryWithRew

from harness.dataset import Demonstrations

#: Key of the team layout in ``Demonstrations.info``.
TEAM_KEY = "team"


def add_agent_id(observations: np.ndarray, agent: int, n_agents: int) -> np.ndarray:
    """Append the one-hot identity of ``agent`` to each row of ``observations`` ``(T, d)``."""
    observations = np.asarray(observations)
    identity = np.zeros((len(observations), n_agents), dtype=observations.dtype)
    identity[:, agent] = 1
    return np.concatenate([observations, identity], axis=1)


@dataclass(frozen=True)
class JointEpisode:
    """One episode of a team, every agent's view of it.

    Attributes:
        agents: The agents' names; index ``k`` of the arrays is agent ``agents[k]``.
        observations: Each agent's own observations (without identity),
            shape ``(n_agents, T + 1, obs_dim)``.
        actions: Each agent's actions, shape ``(n_agents, T)``.
        rewards: Each agent's rewards, shape ``(n_agents, T)``.
        terminal: Whether the episode ended in a terminal state of the MDP
            (false when the horizon cut it, as in MPE).

    """

    agents: tuple[str, ...]
    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminal: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "agents", tuple(self.agents))
        n, t = len(self.agents), self.actions.shape[1] if self.actions.ndim == 2 else -1
        if self.actions.shape != (n, t) or self.rewards.shape != (n, t):
            raise ValueError(
                f"JointEpisode of {n} agents: actions {self.actions.shape} and rewards "
                f"{self.rewards.shape} must both be (n_agents, T)."
            )
        if self.observations.ndim != 3 or self.observations.shape[:2] != (n, t + 1):
            raise ValueError(
                f"JointEpisode of {n} agents and {t} steps: observations have shape "
                f"{self.observations.shape}, expected ({n}, {t + 1}, obs_dim)."
            )

    def __len__(self) -> int:
        return int(self.actions.shape[1])

    @property
    def team_return(self) -> float:
        """The team's return: the sum of every agent's rewards."""
        return float(self.rewards.sum())


def agent_trajectories(episode: JointEpisode) -> list[TrajectoryWithRew]:
    """Split ``episode`` into one trajectory per agent, in agent order, identity appended."""
    n = len(episode.agents)
    return [
        TrajectoryWithRew(
            obs=add_agent_id(episode.observations[k], k, n),
            acts=np.asarray(episode.actions[k]),
            infos=None,
            terminal=episode.terminal,
            rews=np.asarray(episode.rewards[k], dtype=np.float64),
        )
        for k in range(n)
    ]


@dataclass(frozen=True)
class TeamLayout:
    """Which per-agent trajectory is which agent of which joint episode.

    Attributes:
        agents: The agents' names in index order.
        episode: Per trajectory, the index of its joint episode.
        agent: Per trajectory, the index of its agent.

    """

    agents: tuple[str, ...]
    episode: tuple[int, ...]
    agent: tuple[int, ...]

    @classmethod
    def regular(cls, agents: Sequence[str], n_episodes: int) -> TeamLayout:
        """Return the layout of ``n_episodes`` joint episodes stored in turn, agents in order."""
        n = len(agents)
        return cls(
            tuple(agents),
            tuple(e for e in range(n_episodes) for _ in range(n)),
            tuple(k for _ in range(n_episodes) for k in range(n)),
        )

    @classmethod
    def of(cls, demos: Demonstrations) -> TeamLayout:
        """Read and check the layout in ``demos.info["team"]``.

        Raises:
            ValueError: The layout is missing, does not cover every trajectory,
                or a joint episode lacks an agent or has one twice.

        """
        raw = demos.info.get(TEAM_KEY)
        if not isinstance(raw, Mapping):
            raise ValueError(
                f"Demonstrations of '{demos.env}' have no team layout in info['{TEAM_KEY}']; "
                "multi-agent datasets come from MultiAgentEnvSpec.generate."
            )
        missing = [key for key in ("agents", "episode", "agent") if key not in raw]
        if missing:
            raise ValueError(f"info['{TEAM_KEY}'] of '{demos.env}' lacks {missing}.")
        layout = cls(tuple(raw["agents"]), tuple(raw["episode"]), tuple(raw["agent"]))
        for field in ("episode", "agent"):
            if len(getattr(layout, field)) != len(demos):
                raise ValueError(
                    f"info['{TEAM_KEY}']['{field}'] has {len(getattr(layout, field))} entries, "
                    f"but there are {len(demos)} trajectories."
                )
        layout.groups()
        return layout

    def to_info(self) -> dict[str, Any]:
        """Return the JSON-serializable form stored in ``Demonstrations.info["team"]``."""
        return {
            "agents": list(self.agents),
            "episode": list(self.episode),
            "agent": list(self.agent),
        }

    def extended(self, other: TeamLayout) -> TeamLayout:
        """Return this layout followed by ``other``'s, whose episodes are renumbered after ours."""
        if other.agents != self.agents:
            raise ValueError(
                f"Cannot extend a layout of agents {self.agents} by one of {other.agents}."
            )
        start = max(self.episode, default=-1) + 1
        return TeamLayout(
            self.agents,
            self.episode + tuple(start + e for e in other.episode),
            self.agent + other.agent,
        )

    @property
    def n_episodes(self) -> int:
        """Number of joint episodes."""
        return len(set(self.episode))

    def groups(self) -> list[list[int]]:
        """Trajectory indices of each joint episode (in order of first appearance), by agent.

        Raises:
            ValueError: A joint episode lacks an agent or holds one twice.

        """
        n = len(self.agents)
        slots: dict[int, list[int | None]] = {}
        for i, (e, k) in enumerate(zip(self.episode, self.agent, strict=True)):
            if not 0 <= k < n:
                raise ValueError(
                    f"info['{TEAM_KEY}']: trajectory {i} has agent index {k}, expected 0..{n - 1}."
                )
            slot = slots.setdefault(e, [None] * n)
            if slot[k] is not None:
                raise ValueError(
                    f"info['{TEAM_KEY}']: trajectories {slot[k]} and {i} are both agent {k} "
                    f"of joint episode {e}."
                )
            slot[k] = i
        for e, slot in slots.items():
            missing = [k for k, i in enumerate(slot) if i is None]
            if missing:
                raise ValueError(f"info['{TEAM_KEY}']: joint episode {e} lacks agents {missing}.")
        return [list(slot) for slot in slots.values()]  # type: ignore[arg-type]


def to_demonstrations(
    episodes: Sequence[JointEpisode],
    *,
    env: str,
    seed: int | None,
    episode_seeds: Sequence[int | None] | None = None,
    corrupted: np.ndarray | None = None,
    sources: Sequence[str] = (),
    info: Mapping[str, Any] | None = None,
) -> Demonstrations:
    """Build the per-agent dataset of ``episodes``, episode by episode, agents in order.

    Args:
        episodes: The joint episodes, all of the same team.
        env: Registry name of the environment.
        seed: Seed the data was generated with.
        episode_seeds: Per joint episode, the reset seed that replays it;
            stored per trajectory in ``episode_seeds``.
        corrupted: Per-trajectory ground truth ``(len(episodes) * n_agents,)``;
            all clean if ``None``.
        sources: Per-trajectory sources; all ``"expert"`` if empty.
        info: Further provenance; the team layout is added under ``"team"``.

    """
    if not episodes:
        raise ValueError("to_demonstrations needs at least one joint episode.")
    agents = episodes[0].agents
    for e, episode in enumerate(episodes):
        if episode.agents != agents:
            raise ValueError(
                f"Joint episode {e} has agents {episode.agents}, episode 0 has {agents}."
            )
    trajectories = [t for episode in episodes for t in agent_trajectories(episode)]
    if corrupted is None:
        corrupted = np.zeros(len(trajectories), dtype=bool)
    info = dict(info or {})
    seeds = None
    if episode_seeds is not None:
        if len(episode_seeds) != len(episodes):
            raise ValueError(
                f"Got {len(episode_seeds)} episode seeds for {len(episodes)} joint episodes."
            )
        seeds = tuple(s for s in episode_seeds for _ in agents)
    info[TEAM_KEY] = TeamLayout.regular(agents, len(episodes)).to_info()
    return Demonstrations(
        tuple(trajectories), corrupted, env, seed, tuple(sources), info, episode_seeds=seeds
    )


def joint_episodes(demos: Demonstrations) -> list[JointEpisode]:
    """Rebuild the joint episodes of a per-agent dataset (identities removed).

    Raises:
        ValueError: The layout is invalid, an observation's identity block does
            not name its agent, or the agents of one episode differ in length.

    """
    layout = TeamLayout.of(demos)
    n = len(layout.agents)
    episodes = []
    for e, group in enumerate(layout.groups()):
        trajectories = [demos.trajectories[i] for i in group]
        lengths = {len(t.acts) for t in trajectories}
        if len(lengths) != 1:
            raise ValueError(
                f"Joint episode {e} (trajectories {group}) has agents of lengths "
                f"{[len(t.acts) for t in trajectories]}."
            )
        for k, (i, trajectory) in enumerate(zip(group, trajectories, strict=True)):
            expected = np.zeros(n)
            expected[k] = 1
            if not np.array_equal(
                np.asarray(trajectory.obs)[:, -n:],
                np.broadcast_to(expected, (len(trajectory.obs), n)),
            ):
                raise ValueError(
                    f"Trajectory {i} is agent {k} of joint episode {e}, but its observations' "
                    f"last {n} entries are not the one-hot identity of agent {k}."
                )
        episodes.append(
            JointEpisode(
                layout.agents,
                np.stack([np.asarray(t.obs)[:, :-n] for t in trajectories]),
                np.stack([np.asarray(t.acts) for t in trajectories]),
                np.stack([np.asarray(t.rews, dtype=np.float64) for t in trajectories]),
                bool(trajectories[0].terminal),
            )
        )
    return episodes
