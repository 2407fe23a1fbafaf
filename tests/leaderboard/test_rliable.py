"""Our IQM, intervals and probability of improvement against rliable itself, on fixed data.

Runs only where the optional extra is installed (``pip install -c constraints.txt
-e ".[rliable]"``). rliable draws its resamples from NumPy's global generator
whatever ``random_state`` it is given, so the global seed is set before each
call; the two bootstraps use different generators, so their bounds agree up to
Monte-Carlo error, which the tolerances allow for (measured below).
"""

from __future__ import annotations

import numpy as np
import pytest

from harness.leaderboard import stats

rliable_library = pytest.importorskip("rliable.library")
rliable_metrics = pytest.importorskip("rliable.metrics")

#: Runs x tasks. The tasks' means differ a lot, so a bootstrap that resampled
#: across tasks instead of within each would give a much wider interval.
SCORES_X = np.random.default_rng(7).normal(size=(10, 3)) * 0.3 + [0.2, 1.0, 2.0]
SCORES_Y = np.random.default_rng(8).normal(size=(6, 2)) * 0.3 + [0.0, 1.0]
#: rliable's bootstrap is a Python loop over resamples: few enough to keep the test short.
RLIABLE_REPS = 3000
#: The bounds of the two bootstraps differ by Monte-Carlo error only. Measured on
#: this data over seeds 0-19, the standard deviation of our 95% bounds at 10,000
#: resamples is 0.0016/0.0020 (IQM low/high) and 0.0049/0.0033 (probability of
#: improvement); rliable's at 3,000 resamples is about 1.8 times larger. Each
#: tolerance is about 2.5 to 3 standard deviations of the difference, and each
#: still fails a 90% instead of a 95% interval (bounds off by 0.017/0.023 for
#: IQM and 0.042/0.033 for the probability) and an unstratified IQM bootstrap
#: (off by 0.24).
IQM_ATOL = 0.012
IMPROVEMENT_ATOL = 0.025


def _rliable_interval(scores, function) -> tuple[float, float, float]:
    np.random.seed(0)
    point, interval = rliable_library.get_interval_estimates(
        {"algo": scores}, function, reps=RLIABLE_REPS
    )
    low, high = np.asarray(interval["algo"]).reshape(2, -1)[:, 0]
    return float(np.ravel(point["algo"])[0]), float(low), float(high)


def test_iqm_matches_rliable_exactly() -> None:
    assert stats.iqm(SCORES_X) == pytest.approx(rliable_metrics.aggregate_iqm(SCORES_X), abs=1e-12)


def test_stratified_iqm_interval_matches_rliable() -> None:
    ours = stats.stratified_bootstrap(
        [SCORES_X[:, task] for task in range(SCORES_X.shape[1])], stats.pooled_iqm, seed=0
    )
    value, low, high = _rliable_interval(
        SCORES_X, lambda s: np.array([rliable_metrics.aggregate_iqm(s)])
    )
    assert ours.value == pytest.approx(value, abs=1e-12)
    assert (ours.low, ours.high) == pytest.approx((low, high), abs=IQM_ATOL)


def _pairwise_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """rliable's statistic, vectorized: its own calls scipy per task and resample (slow)."""
    diff = x[:, None, :] - y[None, :, :]
    return float(np.mean((diff > 0).mean(axis=(0, 1)) + 0.5 * (diff == 0).mean(axis=(0, 1))))


def test_probability_of_improvement_matches_rliable_exactly() -> None:
    x = SCORES_X[:, :2]
    ours = stats.improvement_probability
    per_task = [ours(x[:, k], SCORES_Y[:, k]) for k in range(2)]
    expected = rliable_metrics.probability_of_improvement(x, SCORES_Y)
    assert float(np.mean(per_task)) == pytest.approx(expected, abs=1e-12)
    assert _pairwise_improvement(x, SCORES_Y) == pytest.approx(expected, abs=1e-12)


def test_probability_of_improvement_interval_matches_rliable() -> None:
    x = SCORES_X[:, :2]
    ours = stats.probability_of_improvement(
        [x[:, k] for k in range(2)], [SCORES_Y[:, k] for k in range(2)], seed=0
    )
    # rliable's independent stratified bootstrap (X's and Y's runs resampled
    # apart, within each task) of the statistic checked equal to rliable's above.
    value, low, high = _rliable_interval((x, SCORES_Y), _pairwise_improvement)
    assert ours.value == pytest.approx(value, abs=1e-12)
    assert (ours.low, ours.high) == pytest.approx((low, high), abs=IMPROVEMENT_ATOL)
