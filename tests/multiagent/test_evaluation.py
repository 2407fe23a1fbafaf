from __future__ import annotations

import numpy as np

from harness.demos import episode_seeds
from harness.evaluation import evaluate
from harness.multiagent.rollout import rollout_joint


class CountingPolicy:
    """Always stays; records the batches it is asked about."""

    def __init__(self) -> None:
        self.batches: list[np.ndarray] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        self.batches.append(np.asarray(observation))
        return np.zeros(len(observation), dtype=np.int64), state


def test_evaluate_runs_the_policy_for_every_agent_and_scores_the_team(spread) -> None:
    policy = CountingPolicy()
    evaluation = evaluate(policy, spread, episodes=3, seed=5)
    # One batched call per step, holding all three agents with their identities.
    assert len(policy.batches) == 3 * 25
    assert all(b.shape == (3, 21) for b in policy.batches)
    np.testing.assert_array_equal(policy.batches[0][:, 18:], np.eye(3))
    played = rollout_joint(spread, [[policy] * 3] * 3, episode_seeds(5, 3), deterministic=True)
    np.testing.assert_array_equal(evaluation.returns, [e.rewards.sum() for e in played])
    np.testing.assert_array_equal(evaluation.lengths, [25, 25, 25])
    reference = spread.reference
    expected = (evaluation.mean - reference.random) / (reference.expert - reference.random)
    assert evaluation.normalized == expected


def test_the_expert_team_scores_about_one(spread) -> None:
    evaluation = evaluate(spread.load_expert(0), spread, episodes=20, seed=77)
    assert 0.8 < evaluation.normalized < 1.2
