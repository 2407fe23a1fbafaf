"""Information-free controls on the leaderboard, on constructed rows with hand-computed IQMs.

Five seeds per cell: IQM drops the lowest and the highest score and averages
the middle three. Normalized returns map to raw ones as -200 + 100 x.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from harness.leaderboard import report
from harness.leaderboard.aggregate import MixedSettingsError, aggregate
from harness.leaderboard.boards import Level
from harness.leaderboard.rows import parse_rows, read_csv

REPS = 300
SEEDS = range(5)
# Per learner and level (n_clean, n_corrupted): the normalized return of seeds 0..4.
SCORES = {
    # sorted 0.0 0.6 0.7 0.8 1.0 -> IQM 0.7; 0.1 0.4 0.5 0.6 0.9 -> 0.5; 0.0 0.2 0.3 0.4 0.9 -> 0.3
    ("bc", (4, 0)): [1.0, 0.6, 0.8, 0.7, 0.0],
    ("bc", (4, 2)): [0.5, 0.9, 0.4, 0.6, 0.1],
    ("bc", (4, 4)): [0.3, 0.2, 0.4, 0.0, 0.9],
    # sorted 0.85 0.9 0.95 1.0 1.0 -> IQM 0.95 at every level
    ("fem", (4, 0)): [1.0, 0.9, 0.95, 1.0, 0.85],
    ("fem", (4, 2)): [0.85, 1.0, 0.9, 1.0, 0.95],
    ("fem", (4, 4)): [0.95, 0.85, 1.0, 0.9, 1.0],
}
CONTROLS = {
    "bc": [0.1, 0.2, 0.0, 0.3, 0.8],  # sorted 0.0 0.1 0.2 0.3 0.8 -> IQM 0.2
    "fem": [0.9, 0.95, 1.0, 0.85, 0.3],  # sorted 0.3 0.85 0.9 0.95 1.0 -> IQM 0.9
}
# Cell IQM minus control IQM, by hand.
VALUES = {
    ("bc", (4, 0)): 0.7 - 0.2,
    ("bc", (4, 2)): 0.5 - 0.2,
    ("bc", (4, 4)): 0.3 - 0.2,
    ("fem", (4, 0)): 0.95 - 0.9,
    ("fem", (4, 2)): 0.95 - 0.9,
    ("fem", (4, 4)): 0.95 - 0.9,
}
# Robustness: trapezoids over shares 0, 1/3, 1/2, divided by 0.5.
# bc: ((0.7 + 0.5) / 2 / 3 + (0.5 + 0.3) / 2 / 6) / 0.5 = 0.8 / 1.5 = 0.5333...
ROBUSTNESS = {"bc": (0.2 + 0.4 / 6) / 0.5, "fem": 0.95}
ROBUSTNESS_MINUS_CONTROL = {"bc": ROBUSTNESS["bc"] - 0.2, "fem": 0.95 - 0.9}


def task_rows(make_row, labels=("bc", "fem")):
    return [
        make_row(
            label=label,
            n_corrupted=level[1],
            seed=seed,
            normalized=SCORES[(label, level)][seed],
        )
        for (label, level) in SCORES
        if label in labels
        for seed in SEEDS
    ]


def control_rows(make_row, labels=("bc", "fem"), rollouts=10, scores=CONTROLS):
    return [
        make_row(
            label=label,
            corruption="random",
            n_clean=0,
            n_corrupted=rollouts,
            seed=seed,
            normalized=scores[label][seed],
        )
        for label in labels
        for seed in SEEDS
    ]


def board_of(rows):
    leaderboard = aggregate(parse_rows(rows, "t"), reference_learner="bc", reps=REPS)
    (board,) = leaderboard.boards
    return leaderboard, board


def test_value_from_demonstrations_is_the_cell_iqm_minus_the_control_iqm(make_row) -> None:
    leaderboard, board = board_of(task_rows(make_row) + control_rows(make_row))
    # Control rows make no board of their own (no `random` board at 0 clean).
    assert (board.env, board.corruption, board.levels) == (
        "mountaincar",
        "action-flip",
        (Level(4, 0), Level(4, 2), Level(4, 4)),
    )
    assert [(c.env, c.cell.learner, c.cell.n) for c in leaderboard.controls] == [
        ("mountaincar", "bc", 5),
        ("mountaincar", "fem", 5),
    ]
    assert board.controls["bc"].normalized.value == pytest.approx(0.2)
    assert board.controls["fem"].normalized.value == pytest.approx(0.9)
    assert board.controls["bc"].level == Level(0, 10)
    assert board.controls["bc"].mean_return == pytest.approx(-200 + 100 * 0.28)
    for (label, (n_clean, n_corrupted)), value in VALUES.items():
        interval = board.values[(label, Level(n_clean, n_corrupted))]
        assert interval.value == pytest.approx(value), (label, n_corrupted)
        assert interval.low <= interval.high
    for label, value in ROBUSTNESS.items():
        assert board.scores[label].value == pytest.approx(value)
        assert board.value_scores[label].value == pytest.approx(ROBUSTNESS_MINUS_CONTROL[label])


def test_constant_scores_give_an_exact_difference_and_interval(make_row) -> None:
    rows = [make_row(label="bc", seed=s, normalized=0.7) for s in SEEDS]
    rows += [
        make_row(label="bc", corruption="random", n_clean=0, n_corrupted=10, seed=s, normalized=0.2)
        for s in SEEDS
    ]
    _, board = board_of(rows)
    value = board.values[("bc", Level(4, 0))]
    assert (value.value, value.low, value.high) == pytest.approx((0.5, 0.5, 0.5))


def test_control_rows_leave_every_other_number_unchanged(make_row) -> None:
    plain = report.render(task_rows(make_row), reference_learner="bc")
    with_controls = report.render(
        task_rows(make_row) + control_rows(make_row), reference_learner="bc"
    )
    for name in ("cells.csv", "scores.csv", "detection.csv", "improvement.csv"):
        assert with_controls[name] == plain[name], name
    # The board gains its value section and is otherwise the same.
    board = with_controls["boards/mountaincar--action-flip.md"].decode()
    start = board.index("## Value from demonstrations")
    end = board.index("\n## ", start) + 1
    assert board[:start] + board[end:] == plain["boards/mountaincar--action-flip.md"].decode()
    assert not {"controls.csv", "value.csv"} & set(plain)
    assert "control" not in plain["README.md"].decode().lower()


def test_a_learner_without_control_rows_has_no_value(make_row) -> None:
    _, board = board_of(task_rows(make_row) + control_rows(make_row, labels=("bc",)))
    assert set(board.controls) == {"bc"}
    assert {label for label, _ in board.values} == {"bc"} and set(board.value_scores) == {"bc"}


def test_the_directory_shows_controls_and_values(make_row, tmp_path) -> None:
    rows = task_rows(make_row) + control_rows(make_row)
    files = report.render(rows, reference_learner="bc")
    readme = files["README.md"].decode()
    assert "## Information-free controls" in readme
    assert "on 10 rollouts of the uniformly random policy and no clean demonstration" in readme
    assert re.search(
        r"\| mountaincar \| `bc` \| 0\.20 \[[-0-9.]+, [-0-9.]+\] \| 5 \| 10 \| -172\.0 \|", readme
    )
    assert "[controls.csv](controls.csv)" in readme and "[value.csv](value.csv)" in readme
    board = files["boards/mountaincar--action-flip.md"].decode()
    value_table = board[board.index("## Value from demonstrations") :]
    number = r"\[[-0-9.]+, [-0-9.]+\]"
    assert re.search(
        rf"\| `bc` \| 0\.20 {number} N=5<br>R -172\.0<br>10 random, 0 clean \| 0\.33 {number} "
        rf"\| 0\.50 {number} \| 0\.30 {number} \| 0\.10 {number} \|",
        value_table,
    ), value_table
    # fem ranks first on the main table (robustness 0.95) and so on this one.
    assert value_table.index("`fem`") < value_table.index("`bc`")
    values = files["value.csv"].decode().splitlines()
    assert (
        values[0] == "env,corruption,n_clean,n_corrupted,share,learner,measure,value,ci_low,ci_high"
    )
    assert values[1].startswith("mountaincar,action-flip,4,,,fem,robustness,0.05,")
    assert "mountaincar,action-flip,4,2,0.333333,bc,cell,0.3," in files["value.csv"].decode()
    controls = files["controls.csv"].decode().splitlines()
    assert controls[1].startswith("mountaincar,bc,0,10,5,0,0.2,")
    # The directory regenerates byte for byte from its rows.csv, controls included.
    (tmp_path / "rows.csv").write_bytes(files["rows.csv"])
    assert report.render(read_csv(tmp_path / "rows.csv"), reference_learner="bc") == files


def test_controls_of_one_label_with_two_rollout_counts_are_not_pooled(make_row) -> None:
    rows = task_rows(make_row) + control_rows(make_row, labels=("bc",))
    rows += control_rows(make_row, labels=("bc",), rollouts=5)
    with pytest.raises(MixedSettingsError, match=r"control_rollouts 10 vs 5"):
        board_of(rows)


def test_a_random_corruption_row_with_clean_demonstrations_is_no_control(make_row) -> None:
    runs = parse_rows(
        [
            make_row(corruption="random", n_clean=4, n_corrupted=2),
            make_row(corruption="random", n_clean=0, n_corrupted=10),
        ],
        "t",
    )
    assert {run.n_clean: run.is_control for run in runs} == {4: False, 0: True}


def test_the_statistics_of_the_value_on_small_hand_cases() -> None:
    from harness.leaderboard import stats

    # IQM(0, 1, 2, 3, 4) = mean(1, 2, 3) = 2; IQM(0, 0, 1, 1) = mean(0, 1) = 0.5.
    difference = stats.iqm_difference(
        np.array([4.0, 0.0, 2.0, 1.0, 3.0]), np.array([1.0, 0.0, 1.0, 0.0]), seed=0, reps=REPS
    )
    assert difference.value == pytest.approx(1.5)
    assert difference.low <= difference.value <= difference.high
    # A curve from 1 at share 0 to 0 at share 0.5 has score 0.5; the control's IQM is 0.25.
    gain = stats.robustness_gain(
        [0.0, 0.5], [np.ones(3), np.zeros(3)], np.full(4, 0.25), seed=0, reps=REPS
    )
    assert (gain.value, gain.low, gain.high) == pytest.approx((0.25, 0.25, 0.25))
    # Without a share at or beyond 0.5 there is no score, so no gain either.
    assert math.isnan(
        stats.robustness_gain([0.0, 0.25], [np.ones(3)] * 2, np.zeros(3), seed=0).value
    )


def test_the_best_is_the_learner_whose_score_the_demonstrations_earned(make_row) -> None:
    # fem scores 0.95 but 0.9 fitted on random rollouts alone: it earned 0.05; bc earned
    # 0.533 - 0.2 = 0.333. Without controls fem is the best; rows stay ranked by score.
    _, plain = board_of(task_rows(make_row))
    rows = task_rows(make_row) + control_rows(make_row)
    _, board = board_of(rows)
    assert plain.best == "fem" and board.learners == ("fem", "bc")
    assert board.given_away("fem") == pytest.approx(0.9)
    assert board.best == "bc"
    readme = report.render(rows, reference_learner="bc")["README.md"].decode()
    summary = readme[readme.index("## Summary") : readme.index("## Information-free controls")]
    assert "not named best for it" in summary
    assert re.search(r"\| mountaincar \| \[action-flip\]\([^)]+\) \| `bc` \| 0\.53 ", summary)
    assert "| **0.53** | 0.95 |" in summary


def test_a_control_below_the_random_policy_gives_nothing_away(make_row) -> None:
    # bc's control IQM is -0.5: counted from it, bc would have earned 0.533 + 0.5 = 1.03,
    # more than fem's 0.95 - 0; counted from the random policy's 0, it earned 0.533.
    below = {"bc": [-0.5] * 5, "fem": [0.0] * 5}
    rows = task_rows(make_row) + control_rows(make_row, scores=below)
    _, board = board_of(rows)
    assert (board.given_away("bc"), board.given_away("fem")) == (0.0, 0.0)
    # The value from demonstrations stays the plain difference.
    assert board.value_scores["bc"].value == pytest.approx(ROBUSTNESS["bc"] + 0.5)
    assert board.best == "fem"
