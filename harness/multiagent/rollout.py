"""Running per-agent policies together in a PettingZoo parallel environment.

Every policy follows the stable-baselines3 ``predict`` convention on the
learner's observations (an agent's own observation plus its one-hot
identity, as :func:`harness.multiagent.sharing.add_agent_id` builds them).
Agents that share one policy object are batched into one ``predict`` call per
step, so a shared learned policy costs one call per step.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from harness.multiagent.sharing import JointEpisode

if TYPE_CHECKING:
    from harness.multiagent.spec import MultiAgentEnvSpec
    from harness.policy import Policy


def rollout_joint(
    spec: MultiAgentEnvSpec,
    teams: Sequence[Sequence[Policy]],
    reset_seeds: Sequence[int],
    *,
    deterministic: bool,
) -> list[JointEpisode]:
    """Play one joint episode per team: agent ``k`` of episode ``e`` follows ``teams[e][k]``.

    Episode ``e`` starts from ``env.reset(seed=reset_seeds[e])``; MPE
    environments are deterministic given the reset seed and the actions, so
    the same policies and seeds give the same episodes. An episode stops when
    every agent is done or after ``spec.horizon`` steps.

    Args:
        spec: The multi-agent environment.
        teams: Per episode, one policy per agent in agent order (repeat one
            object to share it: its agents are predicted in one batch).
        reset_seeds: Per episode, the reset seed.
        deterministic: Passed to every ``predict`` call.

    Raises:
        ValueError: A team has the wrong size, ``teams`` and ``reset_seeds``
            differ in length, or some agents end the episode before others
            (not supported: the team must act together).

    """
    agents = spec.agents
    n = len(agents)
    if len(teams) != len(reset_seeds):
        raise ValueError(f"Got {len(teams)} teams but {len(reset_seeds)} reset seeds.")
    identities = np.eye(n, dtype=spec.agent_spaces[0].dtype)
    env = spec.make_parallel_env()
    result = []
    try:
        for e, (policies, reset_seed) in enumerate(zip(teams, reset_seeds, strict=True)):
            if len(policies) != n:
                raise ValueError(
                    f"'{spec.name}' has {n} agents; team {e} has {len(policies)} policies."
                )
            batches: dict[int, list[int]] = {}
            for k, policy in enumerate(policies):
                batches.setdefault(id(policy), []).append(k)
            observations, _ = env.reset(seed=int(reset_seed))
            obs_steps = [_stack(observations, agents, spec.name)]
            act_steps, rew_steps = [], []
            terminal = False
            for _ in range(spec.horizon):
                current = obs_steps[-1]
                actions = np.zeros(n, dtype=np.int64)
                for members in batches.values():
                    batch = np.concatenate([current[members], identities[members]], axis=1)
                    predicted, _ = policies[members[0]].predict(batch, deterministic=deterministic)
                    actions[members] = np.asarray(predicted).reshape(len(members))
                observations, rewards, terminations, truncations, _ = env.step(
                    {a: int(actions[k]) for k, a in enumerate(agents)}
                )
                obs_steps.append(_stack(observations, agents, spec.name))
                act_steps.append(actions)
                rew_steps.append([float(rewards[a]) for a in agents])
                done = [bool(terminations[a] or truncations[a]) for a in agents]
                if any(done) and not all(done):
                    ended = [a for a, d in zip(agents, done, strict=True) if d]
                    raise ValueError(
                        f"In '{spec.name}' agents {ended} ended the episode before the others; "
                        "joint rollouts need the team to end together."
                    )
                if all(done):
                    terminal = all(bool(terminations[a]) for a in agents)
                    break
            result.append(
                JointEpisode(
                    agents,
                    np.stack(obs_steps, axis=1),
                    np.stack(act_steps, axis=1),
                    np.asarray(rew_steps, dtype=np.float64).T,
                    terminal,
                )
            )
    finally:
        env.close()
    return result


def _stack(observations: dict, agents: tuple[str, ...], env: str) -> np.ndarray:
    missing = [a for a in agents if a not in observations]
    if missing:
        raise ValueError(f"'{env}' returned no observation for agents {missing}.")
    return np.stack([np.asarray(observations[a]) for a in agents])
