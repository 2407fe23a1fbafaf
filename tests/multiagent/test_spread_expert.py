from __future__ import annotations

import copy

import numpy as np
import pytest

from harness.demos import episode_seeds
from harness.envs.references import UniformPolicy
from harness.evaluation import evaluate
from harness.multiagent.rollout import rollout_joint
from harness.multiagent.spread_expert import (
    DIRECTIONS,
    assigned_landmarks,
    split_observation,
    steering_scores,
)


def test_expert_beats_random_by_a_wide_margin_over_100_episodes(spread) -> None:
    # Measured as the stored references are: the same 100 start states for both teams.
    reference = spread.reference
    assert (reference.episodes, reference.seed) == (100, 0)
    random_team = evaluate(
        UniformPolicy(copy.deepcopy(spread.spaces[1]), 0), spread, episodes=100, seed=0
    ).returns
    expert_team = evaluate(spread.load_expert(0), spread, episodes=100, seed=0).returns
    assert expert_team.mean() - random_team.mean() > 40
    assert np.all(expert_team > random_team)
    # The stored references are exactly this measurement (harness.envs.references.measure).
    assert round(float(random_team.mean()), 3) == reference.random
    assert round(float(expert_team.mean()), 3) == reference.expert
    assert round(float(expert_team.std()), 3) == reference.expert_std


def test_one_saboteur_costs_the_team_much_of_its_return(spread) -> None:
    expert, saboteur = spread.load_expert(0), spread.load_adversary(0)
    seeds = episode_seeds(3, 20)
    experts = rollout_joint(spread, [[expert] * 3] * 20, seeds, deterministic=True)
    betrayed = rollout_joint(spread, [[saboteur, expert, expert]] * 20, seeds, deterministic=True)
    loss = np.mean([e.team_return for e in experts]) - np.mean([b.team_return for b in betrayed])
    assert loss > 15


def test_steering_brakes_instead_of_overshooting() -> None:
    # At rest, a target to the right: push right (action 2).
    scores = steering_scores(np.zeros((1, 2)), np.array([[0.5, 0.0]]))
    assert scores.argmax() == 2
    # Moving right fast toward a target just ahead: coasting already overshoots, so push left.
    scores = steering_scores(np.array([[1.0, 0.0]]), np.array([[0.3, 0.0]]))
    assert scores.argmax() == 1
    # The stop point of "stay" from rest is the agent itself: score = -distance.
    assert scores.shape == (1, len(DIRECTIONS))
    np.testing.assert_allclose(steering_scores(np.zeros((1, 2)), np.array([[3.0, 4.0]]))[0, 0], -5)


def test_assignment_minimizes_the_total_distance_not_each_agents_own() -> None:
    # The observer is nearest to landmark A (0.3 away), but the teammate is even nearer to A
    # and far from B; the team optimum sends the observer to B (0.5 away).
    landmarks = np.array([[[0.3, 0.0], [0.0, 0.5], [5.0, 5.0]]])
    teammates = np.array([[[0.4, 0.0], [5.0, 4.9]]])
    np.testing.assert_array_equal(assigned_landmarks(landmarks, teammates), [[0.0, 0.5]])


def test_every_agent_of_a_team_computes_the_same_assignment(spread, clean) -> None:
    # Decentralized consistency: at every step the agents head for three distinct landmarks.
    n = spread.n_agents
    for e in range(4):
        obs = [clean.trajectories[3 * e + k].obs for k in range(n)]
        for t in range(len(obs[0])):
            targets = []
            for k in range(n):
                velocity, landmarks, teammates = split_observation(obs[k][t : t + 1], n)
                relative = assigned_landmarks(landmarks, teammates)[0]
                own_position = obs[k][t, 2:4]
                targets.append(np.round(own_position + relative, 4))
            assert len({tuple(x) for x in targets}) == n


def test_split_observation_names_the_missing_columns() -> None:
    with pytest.raises(ValueError, match=r"need at least 14 columns, got shape \(2, 10\)"):
        split_observation(np.zeros((2, 10)), 3)


def test_sampled_expert_is_reproducible_and_differs_from_greedy(spread, clean) -> None:
    obs = np.concatenate([t.obs for t in clean.trajectories])
    first, _ = spread.load_expert(5).predict(obs)
    second, _ = spread.load_expert(5).predict(obs)
    greedy, _ = spread.load_expert(5).predict(obs, deterministic=True)
    np.testing.assert_array_equal(first, second)
    assert 0.02 < np.mean(first != greedy) < 0.4
