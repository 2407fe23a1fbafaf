"""The inner problem: exact per-demonstration scores, exact gradients, converged fits."""

from __future__ import annotations

import re

import numpy as np
import pytest
from imitation.data.types import TrajectoryWithRew
from scipy.optimize import approx_fprime
from scipy.special import logsumexp

from harness.features import OneHotFeatures
from rment_plugin.data import stack_demos
from rment_plugin.likelihood import WeightedMaxEnt, demo_scores


def test_demo_scores_are_average_log_likelihoods(make_instance) -> None:
    rng = np.random.default_rng(0)
    data = make_instance(rng, 5)
    params = rng.normal(size=(data.n_features, data.n_actions))
    expected = []
    for d in range(data.n_demos):
        rows = data.demo == d
        logits = data.features[rows] @ params
        chosen = logits[np.arange(rows.sum()), data.actions[rows]]
        expected.append(np.mean(chosen - logsumexp(logits, axis=1)))
    np.testing.assert_allclose(demo_scores(data, params), expected, rtol=1e-12)


@pytest.mark.parametrize("scale", [1.0, 400.0])
def test_scores_and_objective_hold_with_logits_beyond_exps_safe_range(make_instance, scale) -> None:
    # Scale 400 puts logits far past the unshifted exp's range (|logit| <= 300):
    # the rows must then be shifted, or exp overflows to inf.
    rng = np.random.default_rng(3)
    data = make_instance(rng, 4)
    params = scale * rng.normal(size=(data.n_features, data.n_actions))
    logits = data.features @ params
    chosen = logits[np.arange(len(data.actions)), data.actions] - logsumexp(logits, axis=1)
    expected = np.bincount(data.demo, weights=chosen) / data.lengths
    np.testing.assert_allclose(demo_scores(data, params), expected, rtol=1e-10)
    weights = np.full(4, 0.25)
    value, grad = WeightedMaxEnt(data, weights, l2=0.0).value_and_grad(params.ravel())
    assert value == pytest.approx(-weights @ expected, rel=1e-10)
    assert np.isfinite(grad).all()


def test_gradient_matches_finite_differences(make_instance) -> None:
    rng = np.random.default_rng(1)
    data = make_instance(rng, 6)
    weights = np.array([0.5, 0.0, 0.25, 0.25, 0.0, 0.0])
    problem = WeightedMaxEnt(data, weights, l2=0.1)
    x = rng.normal(size=data.n_features * data.n_actions)
    _, grad = problem.value_and_grad(x)
    numeric = approx_fprime(x, lambda v: problem.value_and_grad(v)[0], 1e-7)
    np.testing.assert_allclose(grad, numeric, atol=1e-5)


def test_objective_is_minus_weighted_scores_plus_l2(make_instance) -> None:
    rng = np.random.default_rng(2)
    data = make_instance(rng, 4)
    weights = np.array([0.5, 0.5, 0.0, 0.0])
    params = rng.normal(size=(data.n_features, data.n_actions))
    value, _ = WeightedMaxEnt(data, weights, l2=0.3).value_and_grad(params.ravel())
    expected = -weights @ demo_scores(data, params) + 0.15 * np.sum(params**2)
    assert value == pytest.approx(expected, rel=1e-12)


def test_solve_reaches_a_stationary_point(make_instance) -> None:
    rng = np.random.default_rng(3)
    data = make_instance(rng, 5)
    problem = WeightedMaxEnt(data, np.full(5, 0.2), l2=1e-3)
    fit = problem.solve(None, tol=1e-10, max_iter=1000)
    _, grad = problem.value_and_grad(fit.params.ravel())
    assert np.abs(grad).max() < 1e-6
    assert fit.iterations > 0


def _traj(obs, acts) -> TrajectoryWithRew:
    return TrajectoryWithRew(
        obs=np.asarray(obs),
        acts=np.asarray(acts),
        infos=None,
        terminal=True,
        rews=np.zeros(len(acts)),
    )


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (
            _traj([0, 1, 2], [1, 4]),
            "Demonstration 1: field 'acts' holds actions 1..4; the action "
            "space has 4 actions (0..3).",
        ),
        (
            _traj([0, 1, 2], [[1, 0], [1, 0]]),
            "Demonstration 1: field 'acts' has shape (2, 2); "
            "RM-ENT needs one discrete action per step, shape (T,).",
        ),
        (_traj([0, 1, 2], [0.5, 1.0]), "Demonstration 1: field 'acts' holds non-integer actions."),
    ],
)
def test_stacking_names_the_trajectory_and_field(bad, message) -> None:
    good = _traj([20, 21, 22], [1, 1])
    with pytest.raises(ValueError, match=re.escape(message)):
        stack_demos([good, bad], OneHotFeatures(25), 4)


def test_stacking_keeps_order_and_drops_final_observations() -> None:
    first, second = _traj([20, 21, 22], [1, 1]), _traj([20, 15], [[0]])
    data = stack_demos([first, second], OneHotFeatures(25), 4)
    np.testing.assert_array_equal(data.actions, [1, 1, 0])
    np.testing.assert_array_equal(data.demo, [0, 0, 1])
    np.testing.assert_array_equal(data.lengths, [2, 1])
    np.testing.assert_array_equal(data.features.argmax(axis=1), [20, 21, 20])


def test_suboptimality_bound_brackets_the_exact_minimum(make_instance) -> None:
    # The screening of restarts relies on value - suboptimality <= minimum <= value.
    rng = np.random.default_rng(4)
    data = make_instance(rng, 6)
    problem = WeightedMaxEnt(data, np.full(6, 1 / 6), l2=1e-3)
    exact = problem.solve(None, tol=1e-12, max_iter=5000)
    for max_iter in (2, 5, 20):
        loose = problem.solve(None, tol=1e-12, max_iter=max_iter)
        assert loose.value - loose.suboptimality <= exact.value <= loose.value
    assert exact.suboptimality < 1e-12


def test_a_subset_keeps_the_chosen_demonstrations_renumbered(make_instance) -> None:
    data = make_instance(np.random.default_rng(3), 5)
    keep = np.array([False, True, False, True, True])
    part = data.subset(keep)
    # Oracle: the kept demonstrations' rows, stacked in order, by a plain loop.
    rows = np.concatenate([np.flatnonzero(data.demo == d) for d in (1, 3, 4)])
    np.testing.assert_array_equal(part.features, data.features[rows])
    np.testing.assert_array_equal(part.actions, data.actions[rows])
    np.testing.assert_array_equal(part.lengths, data.lengths[[1, 3, 4]])
    np.testing.assert_array_equal(part.demo, np.repeat([0, 1, 2], data.lengths[[1, 3, 4]]))
    # Scores of a subset are the kept demonstrations' scores under the same parameters.
    params = np.random.default_rng(4).normal(size=(data.n_features, data.n_actions))
    np.testing.assert_allclose(demo_scores(part, params), demo_scores(data, params)[keep])
