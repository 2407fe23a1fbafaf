"""Evaluating a shared policy by its team return.

The learned policy controls every agent (parameter sharing: each agent feeds
it its own observation plus its identity). The score of an episode is the
team return, the sum of all agents' rewards, so normalized scores compare
with the expert team's and a random team's returns.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from harness.evaluation import Evaluation
from harness.multiagent.rollout import rollout_joint
from harness.seeding import episode_seeds

if TYPE_CHECKING:
    from harness.multiagent.spec import MultiAgentEnvSpec
    from harness.policy import Policy


def evaluate_team(
    policy: Policy,
    spec: MultiAgentEnvSpec,
    *,
    episodes: int,
    seed: int,
    deterministic: bool = True,
) -> Evaluation:
    """Run ``policy`` for every agent for ``episodes`` episodes; return the team returns.

    Episode ``i`` starts from ``reset(seed=episode_seeds(seed, episodes)[i])``
    (:func:`harness.demos.episode_seeds`), so the same policy and seed give the
    same returns, and two policies evaluated with one seed face the same start
    states. Actions are greedy unless ``deterministic`` is false.
    """
    team = [policy] * spec.n_agents
    played = rollout_joint(
        spec, [team] * episodes, episode_seeds(seed, episodes), deterministic=deterministic
    )
    returns = np.array([episode.team_return for episode in played], dtype=np.float64)
    lengths = np.array([len(episode) for episode in played], dtype=np.int64)
    reference = spec.reference
    normalized = None if reference is None else float(reference.normalize(float(returns.mean())))
    return Evaluation(returns, lengths, normalized)
