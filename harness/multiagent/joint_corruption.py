"""Applying a corruption to whole joint demonstrations of a multi-agent dataset.

The per-agent dataset is turned into one trajectory per joint episode of
the team's centralized view (:mod:`harness.multiagent.centralized`), the
corruption is applied there unchanged (its replace mechanics, seeds and
records included), and the result is split back into per-agent trajectories:

* Joint episodes the corruption kept are restored as the original per-agent
  trajectories, labels and sources.
* A relabeled joint episode keeps its agents' trajectories (states,
  rewards) with the new actions; exactly the agents whose own actions
  changed are labeled corrupted, so the labels stay exact even when a
  partial corruption (``step-noise``) leaves an agent untouched. In add mode
  the relabeled episodes are fresh expert joint episodes
  (``team.generate`` with a seed derived from the corruption's), relabeled in
  replace mode, so their originals are known too.
* A rolled-out joint episode becomes ``n_agents`` trajectories; the agents it
  marks (:data:`~harness.multiagent.centralized.CORRUPTED_AGENTS`, every
  agent by default) are labeled corrupted, the others are clean ``"expert"``
  trajectories. Their rewards are equal shares of the team reward, the only
  reward the centralized view reports.
* ``episode_seeds`` holds each trajectory's joint episode seed, and the
  corruption's record gets ``episodes`` (the joint episodes it made) while its
  ``indices`` become the per-agent trajectories it labeled corrupted.

A joint episode counts as corrupted for the corruption (e.g. is not chosen
again in replace mode) if any of its agents is.
"""

from __future__ import annotations

import copy
import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from harness.dataset import CorruptionRecord, Demonstrations
from harness.multiagent.centralized import decode_actions, joint_trajectory, split_joint_trajectory
from harness.multiagent.sharing import TEAM_KEY, TeamLayout, agent_trajectories, joint_episodes
from harness.seeding import derive_seed

if TYPE_CHECKING:
    from harness.corruption import Corruption
    from harness.multiagent.spec import MultiAgentEnvSpec


def to_joint(
    demos: Demonstrations, team: MultiAgentEnvSpec
) -> tuple[Demonstrations, list[list[int]]]:
    """Return the centralized-view dataset of ``demos`` and each joint episode's trajectories."""
    groups = TeamLayout.of(demos).groups()
    n_actions = int(team.spaces[1].n)
    trajectories = tuple(joint_trajectory(e, n_actions) for e in joint_episodes(demos))
    corrupted = np.array([demos.corrupted[g].any() for g in groups], dtype=bool)
    sources = tuple(
        next((demos.sources[i] for i in g if demos.corrupted[i]), demos.sources[g[0]])
        for g in groups
    )
    info = copy.deepcopy({k: v for k, v in demos.info.items() if k != TEAM_KEY})
    seeds = demos.episode_seeds
    joint = Demonstrations(
        trajectories,
        corrupted,
        demos.env,
        demos.seed,
        sources,
        info,
        episode_seeds=None if seeds is None else tuple(seeds[g[0]] for g in groups),
        corruptions=demos.corruptions,
        clean_seed=demos.clean_seed,
    )
    return joint, groups


def from_joint(
    result: Demonstrations,
    given: Demonstrations,
    demos: Demonstrations,
    groups: list[list[int]],
    team: MultiAgentEnvSpec,
    *,
    relabeled: bool,
) -> Demonstrations:
    """Split the corrupted centralized-view dataset ``result`` back into per-agent trajectories.

    Args:
        result: What the corruption returned for ``given``.
        given: The centralized-view dataset the corruption was given (``to_joint(demos)``).
        demos: The per-agent dataset ``given`` was made from.
        groups: Per joint episode of ``given``, its trajectory indices in ``demos``.
        team: The multi-agent environment.
        relabeled: The corruption relabeled given episodes in place (replace
            mode of a relabeling corruption): new episode ``j`` has the states of
            ``given``'s episode ``j``.

    """
    origin = {id(t): g for g, t in enumerate(given.trajectories)}
    n, n_actions = team.n_agents, int(team.spaces[1].n)
    trajectories: list[Any] = []
    corrupted: list[bool] = []
    sources: list[str] = []
    for j, trajectory in enumerate(result.trajectories):
        g = origin.get(id(trajectory))
        if g is not None:
            trajectories += [demos.trajectories[i] for i in groups[g]]
            corrupted += [bool(demos.corrupted[i]) for i in groups[g]]
            sources += [demos.sources[i] for i in groups[g]]
            continue
        if relabeled:
            originals = [demos.trajectories[i] for i in groups[j]]
            actions = decode_actions(trajectory.acts, n, n_actions)
            made = [
                dataclasses.replace(o, acts=actions[:, k].astype(np.asarray(o.acts).dtype))
                for k, o in enumerate(originals)
            ]
            labels = [
                not np.array_equal(o.acts, m.acts) for o, m in zip(originals, made, strict=True)
            ]
        else:
            episode, marked = split_joint_trajectory(trajectory, team.agents, n_actions)
            made = agent_trajectories(episode)
            labels = [k in marked for k in range(n)]
        trajectories += made
        corrupted += labels
        sources += [result.sources[j] if label else "expert" for label in labels]
    info = copy.deepcopy(dict(result.info))
    info[TEAM_KEY] = TeamLayout.regular(team.agents, len(result)).to_info()
    records = result.corruptions
    if len(records) > len(given.corruptions):
        records = (*records[:-1], _per_agent_record(records[-1], corrupted, n))
    seeds = result.episode_seeds
    return Demonstrations(
        tuple(trajectories),
        np.array(corrupted, dtype=bool),
        result.env,
        result.seed,
        tuple(sources),
        info,
        episode_seeds=None if seeds is None else tuple(s for s in seeds for _ in range(n)),
        corruptions=records,
        clean_seed=result.clean_seed,
    )


def _per_agent_record(record: CorruptionRecord, corrupted: list[bool], n: int) -> CorruptionRecord:
    """Move joint ``indices`` to ``episodes``; ``indices`` then lists the corrupted trajectories."""
    episodes = tuple(int(j) for j in record.indices)
    indices = tuple(j * n + k for j in episodes for k in range(n) if corrupted[j * n + k])
    return dataclasses.replace(record, episodes=episodes, indices=indices)


def corrupt_jointly(
    corruption: Corruption,
    demos: Demonstrations,
    team: MultiAgentEnvSpec,
    count: int,
    *,
    seed: int,
    replace: bool = False,
) -> Demonstrations:
    """Apply ``corruption`` to ``count`` whole joint demonstrations of the per-agent ``demos``.

    Args:
        corruption: Any corruption; it sees the team's centralized view.
        demos: The per-agent dataset (with its team layout); never mutated.
        team: The multi-agent environment.
        count: How many corrupted joint demonstrations the result holds.
        seed: Seed of every random choice.
        replace: Corrupt ``count`` of the given joint demonstrations instead
            of adding ``count`` new ones.

    """
    if corruption.relabels and not replace and count > 0:
        return _relabel_fresh(corruption, demos, team, count, seed=seed)
    given, groups = to_joint(demos, team)
    result = corruption.apply(given, team.centralized, count, seed=seed, replace=replace)
    return from_joint(result, given, demos, groups, team, relabeled=corruption.relabels)


def _relabel_fresh(
    corruption: Corruption, demos: Demonstrations, team: MultiAgentEnvSpec, count: int, *, seed: int
) -> Demonstrations:
    """Add mode of a relabeling corruption: relabel fresh expert joint episodes, append them."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}.")
    if demos.env != team.name:
        raise ValueError(
            f"The demonstrations are of environment '{demos.env}', "
            f"but the corruption was given environment '{team.name}'."
        )
    layout = TeamLayout.of(demos)
    fresh = team.generate(count, seed=derive_seed(seed, "expert-states"))
    shared = sorted(set(demos.episode_seeds or []) & set(fresh.episode_seeds or []))
    if shared:
        raise ValueError(
            f"The fresh expert demonstrations share episode seeds {shared} with the given "
            "ones; corrupt with another seed."
        )
    made = corrupt_jointly(corruption, fresh, team, count, seed=seed, replace=True)
    info = copy.deepcopy(dict(demos.info))
    # The record of relabeling `made` in place, moved behind the given trajectories.
    relabeling = made.corruptions[-1]
    record = dataclasses.replace(
        relabeling,
        replace=False,
        indices=tuple(i + len(demos) for i in relabeling.indices),
        episodes=tuple(e + layout.n_episodes for e in relabeling.episodes or ()),
    )
    info[TEAM_KEY] = layout.extended(TeamLayout.of(made)).to_info()
    seeds = None
    if demos.episode_seeds is not None:
        seeds = (*demos.episode_seeds, *made.aligned_episode_seeds())
    return Demonstrations(
        demos.trajectories + made.trajectories,
        np.concatenate([demos.corrupted, made.corrupted]),
        demos.env,
        seed,
        demos.sources + made.sources,
        info,
        episode_seeds=seeds,
        corruptions=(*demos.corruptions, record),
        clean_seed=demos.seed if demos.clean_seed is None else demos.clean_seed,
    )
