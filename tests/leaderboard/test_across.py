"""Scores across environments: mean robustness per corruption and over all boards."""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest

from harness.leaderboard import report
from harness.leaderboard.across import ALL
from harness.leaderboard.aggregate import aggregate
from harness.leaderboard.rows import parse_rows
from harness.leaderboard.stats import NAN_INTERVAL, mean_robustness_gain, mean_robustness_score

REPS = 300


def constant(*values: float, n: int = 3) -> list[np.ndarray]:
    """Strata of ``n`` identical runs per share: every resample gives the same curve."""
    return [np.full(n, v) for v in values]


def test_each_task_weighs_the_same_whatever_its_levels() -> None:
    # By hand (trapezoids over shares 0 to 0.5, divided by 0.5):
    # task A, shares 0 and 0.5 at 1.0 and 0.0: 0.5; task B, five shares at 1.0: 1.0.
    task_a = ([0.0, 0.5], constant(1.0, 0.0))
    task_b = ([0.0, 0.1, 0.2, 0.3, 0.5], constant(1.0, 1.0, 1.0, 1.0, 1.0))
    score = mean_robustness_score([task_a, task_b], seed=0, reps=REPS)
    assert (score.value, score.low, score.high) == pytest.approx((0.75, 0.75, 0.75))


def test_a_task_cut_at_half_and_its_interval_resamples_within_tasks() -> None:
    # Task C: shares 0, 0.25, 0.6 at 1.0, 0.5, 0.1; cut at 0.5 by interpolation:
    # height at 0.5 = 0.5 + (0.1 - 0.5) * (0.25 / 0.35); area / 0.5 by trapezoids.
    at_half = 0.5 + (0.1 - 0.5) * (0.25 / 0.35)
    by_hand = ((1.0 + 0.5) / 2 * 0.25 + (0.5 + at_half) / 2 * 0.25) / 0.5
    task_c = ([0.0, 0.25, 0.6], constant(1.0, 0.5, 0.1))
    noisy = ([0.0, 0.5], [np.array([0.8, 1.0, 1.2]), np.array([0.0, 0.2, 0.4])])
    score = mean_robustness_score([task_c, noisy], seed=3, reps=2000)
    # The noisy task's IQM curve is 1.0 -> 0.2 (IQM of three = their mean): 0.6.
    assert score.value == pytest.approx((by_hand + 0.6) / 2)
    assert score.low < score.value < score.high
    # On any resample the noisy task scores in [0.4, 0.8] and task C the same: the
    # mean's interval is at most half that range wide.
    assert score.high - score.low <= 0.2 + 1e-12


def test_a_task_without_a_level_at_half_leaves_the_mean_undefined() -> None:
    short = ([0.0, 0.25], constant(1.0, 0.9))
    full = ([0.0, 0.5], constant(1.0, 0.0))
    assert mean_robustness_score([short, full], seed=0, reps=REPS) == NAN_INTERVAL


def test_bad_curves_are_errors() -> None:
    with pytest.raises(ValueError, match="at least one task"):
        mean_robustness_score([], seed=0)
    with pytest.raises(ValueError, match="one stratum of runs per share"):
        mean_robustness_score([([0.0, 0.5], constant(1.0))], seed=0)


def rows_of(make_row, cases: dict[tuple[str, str, str], float]) -> list[dict]:
    """Three seeds at share 0 (1.0) and at share 1/2 (the case value) per case."""
    rows, clean = [], set()
    for (env, corruption, label), value in cases.items():
        for seed in range(3):
            if (env, label, seed) not in clean:
                clean.add((env, label, seed))
                rows.append(make_row(env=env, label=label, seed=seed, normalized=1.0))
            rows.append(
                make_row(
                    env=env,
                    label=label,
                    corruption=corruption,
                    n_corrupted=4,
                    seed=seed,
                    normalized=value,
                )  # fmt: skip
            )
    return rows


def test_learners_are_averaged_over_the_environments_of_each_corruption(make_row) -> None:
    # A curve from 1.0 at share 0 to v at share 1/2 scores (1 + v) / 2.
    cases = {
        ("acrobot", "action-flip", "rment"): 0.6,
        ("mountaincar", "action-flip", "rment"): 0.2,
        ("acrobot", "action-flip", "bc"): 0.0,
        ("mountaincar", "action-flip", "bc"): 0.4,
        ("acrobot", "random", "rment"): 1.0,
        ("mountaincar", "random", "rment"): 0.8,
        ("acrobot", "random", "bc"): 0.2,
        # bc never ran mountaincar-random: no mean for it there, nor over all boards.
        ("gridworld", "step-noise", "rment"): 0.0,
    }
    leaderboard = aggregate(parse_rows(rows_of(make_row, cases), "t"), reference_learner="rment")
    scores = {(a.corruption, a.learner): a for a in leaderboard.across}
    # step-noise ran in one environment only: its board's own score says it all.
    assert sorted(scores) == [
        ("action-flip", "bc"),
        ("action-flip", "rment"),
        (ALL, "bc"),
        (ALL, "rment"),
        ("random", "bc"),
        ("random", "rment"),
    ]
    assert scores[("action-flip", "rment")].score.value == pytest.approx((0.8 + 0.6) / 2)
    assert scores[("action-flip", "bc")].score.value == pytest.approx((0.5 + 0.7) / 2)
    assert scores[("random", "rment")].score.value == pytest.approx((1.0 + 0.9) / 2)
    assert math.isnan(scores[("random", "bc")].score.value)
    everything = (0.8 + 0.6 + 1.0 + 0.9 + 0.5) / 5
    assert scores[(ALL, "rment")].score.value == pytest.approx(everything)
    assert math.isnan(scores[(ALL, "bc")].score.value)
    assert (scores[(ALL, "rment")].boards, scores[(ALL, "rment")].envs) == (
        5,
        ("acrobot", "gridworld", "mountaincar"),
    )

    files = report.render(rows_of(make_row, cases), reference_learner="rment")
    readme = files["README.md"].decode()
    assert "| action-flip | 2 | `rment` | 0.60 [0.60, 0.60] | **0.70 [0.70, 0.70]** |" in readme
    assert "| random | 2 | `rment` | — | **0.95 [0.95, 0.95]** |" in readme
    assert "| all | 5 | `rment` | — | **0.76 [0.76, 0.76]** |" in readme
    records = list(csv.DictReader(io.StringIO(files["across.csv"].decode())))
    assert records[0] == {
        "corruption": "action-flip",
        "n_clean": "4",
        "learner": "bc",
        "boards": "2",
        "envs": '["acrobot", "mountaincar"]',
        "robustness": "0.6",
        "ci_low": "0.6",
        "ci_high": "0.6",
        "value": "",
        "value_ci_low": "",
        "value_ci_high": "",
    }
    assert "Value from demonstrations across" not in readme


def test_one_environment_and_one_corruption_has_no_across_table(suite_rows) -> None:
    one_corruption = [r for r in suite_rows if r["corruption"] in ("none", "random")]
    files = report.render(one_corruption, reference_learner="rment")
    assert "across.csv" not in files
    assert "## Across environments" not in files["README.md"].decode()


def test_value_from_demonstrations_is_the_mean_score_minus_the_mean_control() -> None:
    # Tasks score 0.5 and 1.0 (as above); controls of IQM 0.1 and 0.3: gains 0.4 and 0.7.
    task_a = ([0.0, 0.5], constant(1.0, 0.0))
    task_b = ([0.0, 0.5], constant(1.0, 1.0))
    gain = mean_robustness_gain([task_a, task_b], constant(0.1, 0.3), seed=0, reps=REPS)
    assert (gain.value, gain.low, gain.high) == pytest.approx((0.55, 0.55, 0.55))
    noisy_control = [np.array([0.0, 0.1, 0.2]), np.full(3, 0.3)]
    gain = mean_robustness_gain([task_a, task_b], noisy_control, seed=0, reps=2000)
    assert gain.value == pytest.approx(0.55)
    # Only the first control varies: its IQM lies in [0, 0.2], the mean gain in [0.45, 0.65].
    assert 0.45 - 1e-12 <= gain.low < 0.55 < gain.high <= 0.65 + 1e-12
    with pytest.raises(ValueError, match="one control per task"):
        mean_robustness_gain([task_a, task_b], constant(0.1), seed=0)


# Scores (1 + v) / 2: rment 0.8 and 0.6, bc 0.5 and 0.7.
CASES = {
    ("acrobot", "action-flip", "rment"): 0.6,
    ("mountaincar", "action-flip", "rment"): 0.2,
    ("acrobot", "action-flip", "bc"): 0.0,
    ("mountaincar", "action-flip", "bc"): 0.4,
}


def control_rows_of(make_row, control: dict[tuple[str, str], float]) -> list[dict]:
    """Three control seeds (10 random rollouts, no clean one) per environment and label."""
    return [
        make_row(
            env=env,
            label=label,
            corruption="random",
            n_clean=0,
            n_corrupted=10,
            seed=seed,
            normalized=value,
        )  # fmt: skip
        for (env, label), value in control.items()
        for seed in range(3)
    ]


def test_the_across_table_shows_the_value_where_every_board_has_a_control(make_row) -> None:
    control = {("acrobot", "rment"): 0.1, ("mountaincar", "rment"): 0.3, ("acrobot", "bc"): 0.5}
    rows = rows_of(make_row, CASES) + control_rows_of(make_row, control)
    leaderboard = aggregate(parse_rows(rows, "t"), reference_learner="rment")
    (bc, rment) = leaderboard.across
    # Scores 0.8 and 0.6 minus controls 0.1 and 0.3; bc has no mountaincar control.
    assert rment.value.value == pytest.approx((0.7 + 0.3) / 2)
    assert math.isnan(bc.value.value) and bc.score.value == pytest.approx(0.6)
    readme = report.render(rows, reference_learner="rment")["README.md"].decode()
    assert "Value from demonstrations across environments" in readme
    assert "| action-flip | 2 | `rment` | — | **0.50 [0.50, 0.50]** |" in readme


def test_the_best_mean_is_the_one_the_demonstrations_earned(make_row) -> None:
    # Mean scores: rment (0.8 + 0.6) / 2 = 0.7, bc (0.5 + 0.7) / 2 = 0.6. rment's controls
    # (0.9 and 0.5) give it 0.7 away; bc's (-0.4, floored at the random policy's 0, and
    # 0.1) give it 0.05: bc earned 0.55 and is the best, rment 0.
    control = {
        ("acrobot", "rment"): 0.9,
        ("mountaincar", "rment"): 0.5,
        ("acrobot", "bc"): -0.4,
        ("mountaincar", "bc"): 0.1,
    }
    controls = control_rows_of(make_row, control)
    plain = report.render(rows_of(make_row, CASES), reference_learner="rment")
    readme = report.render(rows_of(make_row, CASES) + controls, reference_learner="rment")
    across = "| action-flip | 2 | `{}` | {} | {} |"
    score_bc, score_rment = "0.60 [0.60, 0.60]", "0.70 [0.70, 0.70]"
    assert across.format("rment", score_bc, f"**{score_rment}**") in plain["README.md"].decode()
    text = readme["README.md"].decode()
    assert across.format("bc", f"**{score_bc}**", score_rment) in text
    # The value table bolds its highest value: bc's 0.6 - (-0.4 + 0.1) / 2 = 0.75.
    assert across.format("bc", "**0.75 [0.75, 0.75]**", "0.00 [0.00, 0.00]") in text
