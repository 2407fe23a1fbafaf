"""IQM, stratified bootstrap intervals, robustness score and probability of improvement."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.stats import mannwhitneyu, trim_mean

from harness.leaderboard import stats


def test_iqm_of_known_arrays() -> None:
    # 8 scores: the lowest two and the highest two are dropped.
    assert stats.iqm([100.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, -100.0]) == 3.5
    # 5 scores: floor(1.25) = 1 dropped at each end.
    assert stats.iqm([10.0, 0.0, 1.0, 2.0, -10.0]) == 1.0
    # Fewer than 4 scores: nothing dropped, the plain mean.
    assert stats.iqm([1.0, 2.0, 6.0]) == 3.0


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 7, 10, 13])
def test_iqm_matches_scipy_trim_mean_as_rliable_uses_it(n: int) -> None:
    scores = np.random.default_rng(n).normal(size=n)
    assert stats.iqm(scores) == pytest.approx(trim_mean(scores, 0.25))


def test_iqm_along_an_axis() -> None:
    scores = np.array([[0.0, 1.0, 2.0, 3.0], [4.0, 4.0, 8.0, 100.0]])
    np.testing.assert_allclose(stats.iqm(scores, axis=1), [1.5, 6.0])


def test_iqm_of_nothing_is_an_error() -> None:
    with pytest.raises(ValueError, match=re.escape("IQM of an empty set of scores is undefined.")):
        stats.iqm([])


def test_interval_is_deterministic_for_a_seed() -> None:
    scores = np.array([0.1, 0.5, 0.4, 0.9, 0.7])
    first = stats.iqm_interval(scores, seed=3, reps=500)
    assert first == stats.iqm_interval(scores, seed=3, reps=500)
    assert first != stats.iqm_interval(scores, seed=4, reps=500)
    assert first.value == stats.iqm(scores)
    assert first.low <= first.value <= first.high


def test_interval_of_constant_scores_is_a_point() -> None:
    assert stats.iqm_interval(np.full(4, 0.25), seed=0, reps=100) == stats.Interval(
        0.25, 0.25, 0.25
    )


def test_bootstrap_interval_covers_the_true_mean_at_about_95_percent() -> None:
    # 300 samples of 30 draws from N(0.7, 1); the percentile interval of the
    # mean should contain 0.7 in about 95% of them (slightly fewer for n = 30).
    rng = np.random.default_rng(12345)

    def mean(resampled):
        return resampled[0].mean(axis=1)

    hits = 0
    trials = 300
    for trial in range(trials):
        sample = rng.normal(0.7, 1.0, size=30)
        interval = stats.stratified_bootstrap([sample], mean, seed=trial, reps=1000)
        hits += interval.low <= 0.7 <= interval.high
    coverage = hits / trials
    assert 0.90 <= coverage <= 0.98, coverage


def test_bootstrap_resamples_within_each_stratum() -> None:
    # Stratum means are fixed by construction when every run of a stratum is
    # equal: a stratified resample can never mix the two strata.
    strata = [np.zeros(3), np.ones(5)]

    def share_of_ones(resampled):
        return np.concatenate(resampled, axis=1).mean(axis=1)

    interval = stats.stratified_bootstrap(strata, share_of_ones, seed=0, reps=200)
    assert interval == stats.Interval(5 / 8, 5 / 8, 5 / 8)


def test_bootstrap_rejects_an_empty_stratum() -> None:
    with pytest.raises(ValueError, match=re.escape("Every stratum of a bootstrap needs")):
        stats.stratified_bootstrap([np.ones(2), np.array([])], stats.pooled_iqm, seed=0)


def test_robustness_of_known_curves() -> None:
    shares = np.array([0.0, 0.25, 0.5])
    # Flat at the expert: 1; flat at random: 0; straight from 1 to 0: 0.5.
    assert stats.area_under_curve(shares, np.ones(3)) == 1.0
    assert stats.area_under_curve(shares, np.zeros(3)) == 0.0
    assert stats.area_under_curve(shares, np.array([1.0, 0.5, 0.0])) == 0.5
    # Trapezoids (0.25 * (1 + 0.2) / 2 + 0.25 * (0.2 + 0.6) / 2) / 0.5 = 0.5.
    assert stats.area_under_curve(shares, np.array([1.0, 0.2, 0.6])) == pytest.approx(0.5)


def test_robustness_cuts_the_curve_at_half_by_interpolation() -> None:
    # At 0.5 the curve is interpolated between 0.4 (0.6) and 0.6 (0.2): 0.4.
    # Area = 0.4 * (1 + 0.6) / 2 + 0.1 * (0.6 + 0.4) / 2 = 0.37, over 0.5 = 0.74.
    shares = np.array([0.0, 0.4, 0.6])
    assert stats.area_under_curve(shares, np.array([1.0, 0.6, 0.2])) == pytest.approx(0.74)


def test_robustness_is_undefined_without_share_zero_or_half() -> None:
    assert math.isnan(stats.area_under_curve(np.array([0.0, 0.3]), np.ones(2)))
    assert math.isnan(stats.area_under_curve(np.array([0.1, 0.5]), np.ones(2)))
    assert math.isnan(stats.robustness_score([0.0, 0.3], [np.ones(2)] * 2, seed=0).value)


def test_robustness_needs_increasing_shares() -> None:
    with pytest.raises(ValueError, match=re.escape("must increase strictly, got [0.0, 0.5, 0.5]")):
        stats.area_under_curve(np.array([0.0, 0.5, 0.5]), np.ones(3))


def test_robustness_score_of_runs_uses_the_iqm_curve_and_brackets_it() -> None:
    strata = [np.array([1.0, 1.0, 0.9, 1.1]), np.array([0.5, 0.4, 0.6, 0.5]), np.zeros(4)]
    score = stats.robustness_score([0.0, 0.25, 0.5], strata, seed=1, reps=500)
    # IQM curve: 1.0, 0.5, 0.0 -> (0.25 * 1.5 / 2 + 0.25 * 0.5 / 2) / 0.5 = 0.5.
    assert score.value == pytest.approx(0.5)
    assert score.low < 0.5 < score.high


def test_probability_of_improvement_counts_pairs_and_ties() -> None:
    # X beats Y in 3 of 4 pairs on task 1; ties on task 2 count half.
    x = [np.array([2.0, 3.0]), np.array([1.0, 1.0])]
    y = [np.array([1.0, 2.5]), np.array([1.0, 1.0])]
    # Task 1: (2>1) (2<2.5) (3>1) (3>2.5) -> 3/4. Task 2: all ties -> 1/2.
    result = stats.probability_of_improvement(x, y, seed=0, reps=200)
    assert result.value == pytest.approx((0.75 + 0.5) / 2)
    assert stats.probability_of_improvement(y, y, seed=0, reps=200).value == 0.5


def test_probability_of_improvement_matches_rliable_definition() -> None:
    rng = np.random.default_rng(7)
    x = rng.normal(size=(5, 3))
    y = rng.normal(size=(6, 3)) + 0.3
    expected = np.mean(
        [mannwhitneyu(x[:, k], y[:, k], alternative="greater")[0] / 30 for k in range(3)]
    )
    result = stats.probability_of_improvement(
        [x[:, k] for k in range(3)], [y[:, k] for k in range(3)], seed=0, reps=500
    )
    assert result.value == pytest.approx(expected)
    assert result.low <= result.value <= result.high


def test_probability_of_improvement_needs_matching_tasks() -> None:
    with pytest.raises(ValueError, match=re.escape("X has 2 tasks and Y has 1.")):
        stats.probability_of_improvement([np.ones(2)] * 2, [np.ones(2)], seed=0)
