"""Aggregate statistics of a leaderboard, following rliable (Agarwal et al., NeurIPS 2021).

"Deep Reinforcement Learning at the Edge of the Statistical Precipice"
(https://arxiv.org/abs/2108.13264) recommends, for a handful of runs per task:

* the interquartile mean (IQM): the mean of the middle 50% of the scores,
  robust to an outlier run yet less wasteful than the median;
* 95% *stratified* bootstrap confidence intervals: runs are resampled with
  replacement within each task (here: each corruption level), never across
  tasks, and the interval is the 2.5th to 97.5th percentile of the statistic
  over the resamples (rliable's default ``percentile`` method);
* the probability of improvement ``P(X > Y)``: for each task, the chance that a
  random run of algorithm X scores higher than a random run of Y (ties count
  half, the Mann-Whitney U statistic divided by ``m * n``), averaged over tasks.

The robustness score is this project's summary of a return-vs-corruption
curve; see :func:`robustness_score`. Its mean over tasks
(:func:`mean_robustness_score`) is rliable's aggregate over tasks: one
stratified bootstrap over every task and level. The value from demonstrations compares a
score with the same learner's information-free control
(:func:`iqm_difference`, :func:`robustness_gain`).

Everything here is written with NumPy rather than depending on ``rliable``.
rliable 1.2.0 does install beside this project's pins (numpy 1.26), but its
import fails under pandas 3 (its dependency ``arch`` 7.2 calls pandas'
``deprecate_kwarg`` with the old signature), and its bootstrap draws from
NumPy's global generator whatever ``random_state`` it is given. Here every
random draw comes from a generator built from an explicit seed, so the same
scores always give the same intervals. ``tests/leaderboard/test_rliable.py``
checks these functions against rliable where the optional extra ``rliable``
is installed.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

#: Bootstrap resamples per interval. rliable's examples use 2,000 to 50,000;
#: 10,000 puts the Monte-Carlo error of a 95% bound well below the printed digits.
DEFAULT_REPS = 10_000
#: Share of the scores IQM drops at each end.
TRIM = 0.25
#: Corruption shares the robustness score integrates over.
SHARE_RANGE = (0.0, 0.5)


@dataclass(frozen=True)
class Interval:
    """A point estimate with its bootstrap confidence interval.

    Attributes:
        value: The statistic on the observed scores.
        low: Lower bound of the interval.
        high: Upper bound of the interval.

    """

    value: float
    low: float
    high: float


NAN_INTERVAL = Interval(float("nan"), float("nan"), float("nan"))


def bootstrap_seed(*parts: object) -> int:
    """Return a stable seed made from names: the same parts always seed the same resamples."""
    return zlib.crc32("|".join(str(p) for p in parts).encode())


def iqm(scores: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """Interquartile mean: the mean after dropping the lowest and highest 25%.

    Matches ``scipy.stats.trim_mean(scores, 0.25)``, which rliable uses:
    ``floor(0.25 * n)`` scores are dropped at each end, so for fewer than four
    scores nothing is dropped and IQM is the plain mean.

    Args:
        scores: The scores; with ``axis=None`` all of them are pooled.
        axis: Axis to reduce; ``None`` flattens first.

    Returns:
        A float for ``axis=None``, otherwise an array without ``axis``.

    """
    scores = np.asarray(scores, dtype=np.float64)
    if axis is None:
        scores, axis = scores.reshape(-1), 0
    n = scores.shape[axis]
    if n == 0:
        raise ValueError("IQM of an empty set of scores is undefined.")
    cut = int(TRIM * n)
    ordered = np.sort(scores, axis=axis)
    middle = np.take(ordered, np.arange(cut, n - cut), axis=axis)
    result = middle.mean(axis=axis)
    return float(result) if np.ndim(result) == 0 else result


def _resample(
    strata: Sequence[np.ndarray], reps: int, rng: np.random.Generator
) -> list[np.ndarray]:
    """Return, per stratum, ``(reps, n)`` scores drawn with replacement from it."""
    draws = []
    for stratum in strata:
        n = len(stratum)
        draws.append(stratum[rng.integers(0, n, size=(reps, n))])
    return draws


def stratified_bootstrap(
    strata: Sequence[np.ndarray],
    statistic: Callable[[Sequence[np.ndarray]], np.ndarray],
    *,
    seed: int,
    reps: int = DEFAULT_REPS,
    confidence: float = 0.95,
) -> Interval:
    """Percentile confidence interval of ``statistic`` under a stratified bootstrap.

    Args:
        strata: Scores of each stratum (task), shape ``(n_i,)``; strata may
            differ in size. Runs are resampled within each stratum.
        statistic: Maps a list of per-stratum arrays of shape ``(reps, n_i)``
            to the statistic of each resample, shape ``(reps,)``. Called once
            on the observed scores (``reps = 1``) and once on all resamples.
        seed: Seed of the resampling generator.
        reps: Number of bootstrap resamples.
        confidence: Coverage of the interval.

    Returns:
        The statistic on the observed scores and the interval's bounds.

    """
    strata = [np.asarray(s, dtype=np.float64).reshape(-1) for s in strata]
    if not strata or any(len(s) == 0 for s in strata):
        raise ValueError("Every stratum of a bootstrap needs at least one score.")
    value = float(statistic([s[None, :] for s in strata])[0])
    rng = np.random.default_rng(seed)
    estimates = statistic(_resample(strata, reps, rng))
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(estimates, [alpha, 1.0 - alpha])
    return Interval(value, float(low), float(high))


def pooled_iqm(resampled: Sequence[np.ndarray]) -> np.ndarray:
    """IQM over all strata pooled, per resample (a ``statistic`` for the bootstrap)."""
    return iqm(np.concatenate(resampled, axis=1), axis=1)


def iqm_interval(scores: np.ndarray, *, seed: int, reps: int = DEFAULT_REPS) -> Interval:
    """IQM of one set of runs with its 95% bootstrap interval (a single stratum)."""
    return stratified_bootstrap([scores], pooled_iqm, seed=seed, reps=reps)


def iqm_difference(
    x: np.ndarray, y: np.ndarray, *, seed: int, reps: int = DEFAULT_REPS
) -> Interval:
    """IQM of the runs ``x`` minus IQM of the runs ``y``, with its 95% bootstrap interval.

    ``x`` and ``y`` are two experiments (a cell and the learner's control), so
    their runs are resampled independently, each set within itself (two
    strata, as rliable's ``StratifiedIndependentBootstrap`` does for the
    probability of improvement).

    Args:
        x: Scores of the first set of runs, shape ``(m,)``.
        y: Scores of the second, shape ``(n,)``.
        seed: Seed of the resampling generator.
        reps: Number of bootstrap resamples.

    """

    def statistic(resampled: Sequence[np.ndarray]) -> np.ndarray:
        return iqm(resampled[0], axis=1) - iqm(resampled[1], axis=1)

    return stratified_bootstrap([x, y], statistic, seed=seed, reps=reps)


def area_under_curve(shares: np.ndarray, values: np.ndarray) -> np.ndarray | float:
    """Robustness score(s) of curve(s) sampled at ``shares``; see :func:`robustness_score`.

    Args:
        shares: Increasing corruption shares, shape ``(L,)``.
        values: Normalized returns at those shares, shape ``(L,)`` or ``(R, L)``.

    Returns:
        One score, or ``(R,)`` scores; ``nan`` when the shares do not span
        ``SHARE_RANGE``.

    """
    shares = np.asarray(shares, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    start, stop = SHARE_RANGE
    if shares.ndim != 1 or values.shape[-1] != len(shares):
        raise ValueError(f"shares {shares.shape} and values {values.shape} do not match.")
    if np.any(np.diff(shares) <= 0):
        raise ValueError(f"Corruption shares must increase strictly, got {shares.tolist()}.")
    if len(shares) < 2 or shares[0] > start or shares[-1] < stop:
        nan = np.full(values.shape[:-1], np.nan)
        return float(nan) if values.ndim == 1 else nan
    # Cut the piecewise-linear curve at `stop`: keep the shares inside the range
    # and add the point at `stop` interpolated from its two neighbours.
    inside = shares < stop
    after = int(np.argmax(shares >= stop))
    before = after - 1
    t = (stop - shares[before]) / (shares[after] - shares[before])
    at_stop = values[..., before] + t * (values[..., after] - values[..., before])
    x = np.append(shares[inside], stop)
    y = np.concatenate([values[..., inside], at_stop[..., None]], axis=-1)
    area = np.sum((y[..., 1:] + y[..., :-1]) * np.diff(x) / 2.0, axis=-1)
    score = area / (stop - start)
    return float(score) if values.ndim == 1 else score


def robustness_score(
    shares: Sequence[float], strata: Sequence[np.ndarray], *, seed: int, reps: int = DEFAULT_REPS
) -> Interval:
    """Area under the IQM normalized-return curve over shares 0 to 0.5, scaled, with its CI.

    The curve joins the IQM normalized return measured at each corruption
    share by straight lines (trapezoid rule). Where 0.5 lies between two
    measured shares, the curve is cut at 0.5 by linear interpolation between
    them; shares above 0.5 count only through that interpolation. The area is
    divided by the width of the range (0.5), so a learner at the expert's
    level at every share scores 1 and one at the random policy's level scores
    0; values are not clipped (beating the expert scores above 1). The score
    is undefined (``nan``) unless share 0 and a share of at least 0.5 were
    measured: extrapolating a curve would flatter or punish it arbitrarily.

    The interval comes from the stratified bootstrap: seeds are resampled
    within each share, the IQM curve and its area recomputed.

    Args:
        shares: Increasing corruption shares, shape ``(L,)``.
        strata: Normalized returns of the runs at each share.
        seed: Seed of the resampling generator.
        reps: Number of bootstrap resamples.

    """
    shares_array = np.asarray(shares, dtype=np.float64)

    def statistic(resampled: Sequence[np.ndarray]) -> np.ndarray:
        return _curve_area(shares_array, resampled)

    if np.isnan(area_under_curve(shares_array, np.zeros(len(shares_array)))):
        return NAN_INTERVAL
    return stratified_bootstrap(strata, statistic, seed=seed, reps=reps)


def _curve_area(shares: np.ndarray, resampled: Sequence[np.ndarray]) -> np.ndarray:
    """Robustness score of each resample of the per-share runs, shape ``(reps,)``."""
    curve = np.stack([iqm(r, axis=1) for r in resampled], axis=1)
    return np.atleast_1d(area_under_curve(shares, curve))


def mean_robustness_score(
    curves: Sequence[tuple[Sequence[float], Sequence[np.ndarray]]],
    *,
    seed: int,
    reps: int = DEFAULT_REPS,
) -> Interval:
    """Mean of several tasks' robustness scores (:func:`robustness_score`), with its CI.

    Each task weighs the same, however many levels it measured. The interval
    comes from one stratified bootstrap over every (task, share) stratum: seeds
    are resampled within each, never across tasks or shares, and each task's
    curve and score recomputed. Undefined (``nan``) if any task's score is.

    Args:
        curves: Per task, its increasing shares ``(L,)`` and the normalized
            returns of the runs at each share.
        seed: Seed of the resampling generator.
        reps: Number of bootstrap resamples.

    Raises:
        ValueError: No task, or a task whose shares and strata differ in number.

    """
    return _mean_over_tasks(curves, None, seed=seed, reps=reps)


def mean_robustness_gain(
    curves: Sequence[tuple[Sequence[float], Sequence[np.ndarray]]],
    controls: Sequence[np.ndarray],
    *,
    seed: int,
    reps: int = DEFAULT_REPS,
) -> Interval:
    """Mean over tasks of :func:`robustness_gain`: each task's score minus its control's IQM.

    As :func:`mean_robustness_score`, with each task's control runs one more
    stratum of the bootstrap.

    Args:
        curves: Per task, its shares and the normalized returns at each.
        controls: Per task, the normalized returns of the learner's control runs.
        seed: Seed of the resampling generator.
        reps: Number of bootstrap resamples.

    Raises:
        ValueError: As :func:`mean_robustness_score`, or not one control per task.

    """
    if len(controls) != len(curves):
        raise ValueError("A mean robustness gain needs one control per task.")
    return _mean_over_tasks(curves, controls, seed=seed, reps=reps)


def _mean_over_tasks(
    curves: Sequence[tuple[Sequence[float], Sequence[np.ndarray]]],
    controls: Sequence[np.ndarray] | None,
    *,
    seed: int,
    reps: int,
) -> Interval:
    if not curves:
        raise ValueError("A mean robustness score needs at least one task.")
    shares = [np.asarray(s, dtype=np.float64) for s, _ in curves]
    if any(len(s) != len(strata) for s, (_, strata) in zip(shares, curves, strict=True)):
        raise ValueError("Every task needs one stratum of runs per share.")
    if any(np.isnan(area_under_curve(s, np.zeros(len(s)))) for s in shares):
        return NAN_INTERVAL
    sizes = np.array([len(s) for s in shares])
    ends = np.cumsum(sizes)
    starts = ends - sizes
    n_curve_strata = int(ends[-1])

    def statistic(resampled: Sequence[np.ndarray]) -> np.ndarray:
        areas = [
            _curve_area(s, resampled[a:b]) for s, a, b in zip(shares, starts, ends, strict=True)
        ]
        if controls is not None:
            areas = [
                area - iqm(control, axis=1)
                for area, control in zip(areas, resampled[n_curve_strata:], strict=True)
            ]
        return np.mean(areas, axis=0)

    strata = [stratum for _, task in curves for stratum in task]
    return stratified_bootstrap([*strata, *(controls or [])], statistic, seed=seed, reps=reps)


def robustness_gain(
    shares: Sequence[float],
    strata: Sequence[np.ndarray],
    control: np.ndarray,
    *,
    seed: int,
    reps: int = DEFAULT_REPS,
) -> Interval:
    """Robustness score (:func:`robustness_score`) minus the IQM of the control runs, with its CI.

    The score is the curve's mean height over shares 0 to 0.5, so this is the
    mean over that range of the curve's height above the control: the part of
    the score the demonstrations earned. The interval resamples the seeds
    within every share and, independently, the control's runs.

    Args:
        shares: Increasing corruption shares, shape ``(L,)``.
        strata: Normalized returns of the runs at each share.
        control: Normalized returns of the learner's control runs.
        seed: Seed of the resampling generator.
        reps: Number of bootstrap resamples.

    """
    shares_array = np.asarray(shares, dtype=np.float64)

    def statistic(resampled: Sequence[np.ndarray]) -> np.ndarray:
        return _curve_area(shares_array, resampled[:-1]) - iqm(resampled[-1], axis=1)

    if np.isnan(area_under_curve(shares_array, np.zeros(len(shares_array)))):
        return NAN_INTERVAL
    return stratified_bootstrap([*strata, control], statistic, seed=seed, reps=reps)


def improvement_probability(x: np.ndarray, y: np.ndarray) -> np.ndarray | float:
    """``P(X > Y) + P(X = Y) / 2`` over all pairs of a run of X and a run of Y.

    Args:
        x: Scores of X, shape ``(m,)`` or ``(R, m)`` (a batch of resamples).
        y: Scores of Y, shape ``(n,)`` or ``(R, n)``.

    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    diff = x[..., :, None] - y[..., None, :]
    wins = (diff > 0).astype(np.float64) + 0.5 * (diff == 0)
    result = wins.mean(axis=(-2, -1))
    return float(result) if np.ndim(result) == 0 else result


def probability_of_improvement(
    x_strata: Sequence[np.ndarray],
    y_strata: Sequence[np.ndarray],
    *,
    seed: int,
    reps: int = DEFAULT_REPS,
) -> Interval:
    """Probability of improvement of X over Y as rliable defines it, with its CI.

    For each task ``k`` it is the Mann-Whitney ``U`` of X's runs against Y's
    runs divided by ``m_k * n_k``; the result is the mean over tasks. The
    interval resamples X's and Y's runs independently within each task
    (rliable's ``StratifiedIndependentBootstrap``).

    Args:
        x_strata: Scores of X per task.
        y_strata: Scores of Y per task, in the same task order.
        seed: Seed of the resampling generator.
        reps: Number of bootstrap resamples.

    """
    if len(x_strata) != len(y_strata):
        raise ValueError(f"X has {len(x_strata)} tasks and Y has {len(y_strata)}.")
    tasks = len(x_strata)

    def statistic(resampled: Sequence[np.ndarray]) -> np.ndarray:
        per_task = [
            improvement_probability(resampled[k], resampled[tasks + k]) for k in range(tasks)
        ]
        return np.mean(np.stack([np.atleast_1d(p) for p in per_task], axis=0), axis=0)

    return stratified_bootstrap(list(x_strata) + list(y_strata), statistic, seed=seed, reps=reps)
