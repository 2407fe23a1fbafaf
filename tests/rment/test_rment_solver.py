"""The outer search: exact weight steps and global optimality against brute force."""

from __future__ import annotations

import itertools
import math
import re

import numpy as np
import pytest

from rment_plugin.auto_m import BeatsUniform, solve_auto
from rment_plugin.likelihood import WeightedMaxEnt
from rment_plugin.solver import SearchSettings, TopM, solve_top_m

L2 = 1e-3


def _inner_value(data, weights: np.ndarray) -> float:
    problem = WeightedMaxEnt(data, weights / weights.sum(), L2)
    return problem.solve(None, tol=1e-13, max_iter=5000).value


def brute_force_top_m(data, m: int) -> float:
    """The global optimum of the paper's problem: the best inner fit over every M-subset."""
    best = math.inf
    for subset in itertools.combinations(range(data.n_demos), m):
        weights = np.zeros(data.n_demos)
        weights[list(subset)] = 1.0
        best = min(best, _inner_value(data, weights))
    return best


def test_top_m_step_fills_the_best_scores_and_splits_the_remainder() -> None:
    scores = np.array([3.0, 1.0, 2.0, 0.0])
    np.testing.assert_array_equal(TopM(2.5).select(scores, np.zeros(1)), [1.0, 0.5, 1.0, 0.0])
    np.testing.assert_array_equal(TopM(1).select(scores, np.zeros(1)), [1.0, 0.0, 0.0, 0.0])


@pytest.mark.parametrize(("m", "count"), [(2.0, 10), (2.5, 30), (5.0, 1), (0.5, 5)])
def test_top_m_enumerates_every_vertex_once(m, count) -> None:
    vertices = [tuple(v) for v in TopM(m).vertices(5)]
    assert len(vertices) == len(set(vertices)) == count == TopM(m).n_vertices(5)
    assert all(sum(v) == pytest.approx(m) for v in vertices)


@pytest.mark.parametrize("trial", range(8))
@pytest.mark.parametrize("exact_limit", [512, 0], ids=["enumeration", "alternation"])
def test_objective_equals_the_brute_force_optimum(make_instance, trial, exact_limit) -> None:
    rng = np.random.default_rng(100 + trial)
    n_demos = int(rng.integers(3, 11))
    m = int(rng.integers(1, n_demos + 1))
    data = make_instance(rng, n_demos)
    settings = SearchSettings(l2=L2, exact_limit=exact_limit)
    solution = solve_top_m(data, m, settings, seed=trial)
    assert solution.method == ("enumeration" if exact_limit else "alternation")
    assert solution.objective == pytest.approx(brute_force_top_m(data, m), abs=1e-6)
    assert solution.mass == pytest.approx(m)
    # The reported objective is the paper's at the reported point.
    expected = -(solution.weights @ solution.scores) / m + 0.5 * L2 * np.sum(solution.params**2)
    assert solution.objective == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("trial", range(4))
@pytest.mark.parametrize("exact_limit", [512, 0], ids=["enumeration", "alternation"])
def test_fractional_m_matches_brute_force_over_fractional_vertices(
    make_instance, trial, exact_limit
) -> None:
    # Seed 7 has a local optimum that only moving the fraction within the support escapes.
    rng = np.random.default_rng(7 + trial)
    data = make_instance(rng, 6)
    best = min(_inner_value(data, v) for v in TopM(2.5).vertices(6))
    solution = solve_top_m(data, 2.5, SearchSettings(l2=L2, exact_limit=exact_limit))
    assert solution.objective == pytest.approx(best, abs=1e-6)
    assert sorted(solution.weights.tolist())[-3:] == [0.5, 1.0, 1.0]


@pytest.mark.parametrize("trial", range(4))
@pytest.mark.parametrize("exact_limit", [512, 0], ids=["enumeration", "alternation"])
def test_automatic_rule_equals_brute_force_over_all_subsets(make_instance, trial, exact_limit):
    rng = np.random.default_rng(200 + trial)
    data = make_instance(rng, int(rng.integers(3, 9)))
    baseline = math.log(data.n_actions)
    best = math.inf
    for size in range(1, data.n_demos + 1):
        for subset in itertools.combinations(range(data.n_demos), size):
            weights = np.zeros(data.n_demos)
            weights[list(subset)] = 1.0
            best = min(best, size * (_inner_value(data, weights) - baseline))
    solution = solve_auto(data, SearchSettings(l2=L2, exact_limit=exact_limit), seed=trial)
    assert solution.objective == pytest.approx(best, abs=1e-6)
    assert set(np.unique(solution.weights)) <= {0.0, 1.0}


def test_automatic_step_keeps_what_beats_chance_or_else_the_best() -> None:
    step = BeatsUniform(baseline=math.log(3), l2=0.0)
    scores = np.array([-0.2, -1.5, -1.0, -3.0])
    np.testing.assert_array_equal(step.select(scores, np.zeros(1)), [1, 0, 1, 0])
    np.testing.assert_array_equal(step.select(scores - 5, np.zeros(1)), [1, 0, 0, 0])


def test_same_seed_same_solution(make_instance) -> None:
    data = make_instance(np.random.default_rng(5), 14)
    first = solve_top_m(data, 9, SearchSettings(restarts=4), seed=3)
    second = solve_top_m(data, 9, SearchSettings(restarts=4), seed=3)
    np.testing.assert_array_equal(first.weights, second.weights)
    np.testing.assert_array_equal(first.params, second.params)
    assert first.method == "alternation" and first.starts == 5


def test_m_outside_the_demonstrations_is_rejected(make_instance) -> None:
    data = make_instance(np.random.default_rng(0), 3)
    with pytest.raises(
        ValueError, match=re.escape("M must lie in (0, 3] for 3 demonstrations, got 4")
    ):
        solve_top_m(data, 4, SearchSettings())
