"""Grouping rows into boards and computing every leaderboard number on constructed rows."""

from __future__ import annotations

import math
import re

import pytest

from harness.leaderboard.aggregate import aggregate
from harness.leaderboard.boards import Level
from harness.leaderboard.rows import parse_rows

REPS = 300


def _board(leaderboard, corruption):
    return next(b for b in leaderboard.boards if b.corruption == corruption)


def test_boards_share_the_zero_level_of_their_environment(suite_rows) -> None:
    leaderboard = aggregate(parse_rows(suite_rows, "t"), reference_learner="rment", reps=REPS)
    assert [(b.env, b.corruption, b.n_clean) for b in leaderboard.boards] == [
        ("mountaincar", "action-flip", 4),
        ("mountaincar", "random", 4),
    ]
    for board in leaderboard.boards:
        assert board.levels == (Level(4, 0), Level(4, 2), Level(4, 4))
        assert board.cells[("bc", Level(4, 0))].n == 3


def test_cells_hold_iqm_n_and_raw_return(suite_rows) -> None:
    board = _board(
        aggregate(parse_rows(suite_rows, "t"), reference_learner="rment", reps=REPS), "random"
    )
    cell = board.cells[("bc", Level(4, 4))]
    # Seeds score 0.2 - 0.01, 0.2, 0.2 + 0.01: IQM of three is their mean.
    assert cell.normalized.value == pytest.approx(0.2)
    assert cell.normalized.low < 0.2 < cell.normalized.high
    assert (cell.n, cell.failed, cell.seeds) == (3, 0, (0, 1, 2))
    assert cell.mean_return == pytest.approx(-180.0)


def test_rows_are_ranked_by_robustness(suite_rows) -> None:
    board = _board(
        aggregate(parse_rows(suite_rows, "t"), reference_learner="rment", reps=REPS), "action-flip"
    )
    # Straight lines: RM-ENT from 1.0 to 0.9 (mean 0.95), BC from 0.9 to 0.2 (mean 0.55).
    assert board.learners == ("rment", "bc")
    assert board.scores["rment"].value == pytest.approx(0.95)
    assert board.scores["bc"].value == pytest.approx(0.55)
    assert board.best == "rment"


def test_failed_rows_are_counted_not_averaged(suite_rows, make_row) -> None:
    failed = make_row(label="bc", corruption="random", n_corrupted=4, seed=3, status="failed")
    board = _board(
        aggregate(parse_rows([*suite_rows, failed], "t"), reference_learner="rment", reps=REPS),
        "random",
    )
    cell = board.cells[("bc", Level(4, 4))]
    assert (cell.n, cell.failed) == (3, 1)
    assert cell.normalized.value == pytest.approx(0.2)


def test_detection_is_averaged_where_defined(suite_rows) -> None:
    board = _board(
        aggregate(parse_rows(suite_rows, "t"), reference_learner="rment", reps=REPS), "action-flip"
    )
    assert {d.learner for d in board.detection} == {"rment"}
    zero, two, _ = board.detection
    assert zero.level == Level(4, 0) and zero.n == 3 and math.isnan(zero.precision)
    assert two.level == Level(4, 2)
    assert (two.precision, two.auroc) == (1.0, 0.9)
    assert two.recall == pytest.approx((0.5 + 1.0 + 1.0) / 3)


def test_improvement_of_rment_over_each_baseline(suite_rows) -> None:
    board = _board(
        aggregate(parse_rows(suite_rows, "t"), reference_learner="rment", reps=REPS), "action-flip"
    )
    (improvement,) = board.improvements
    assert (improvement.learner, improvement.baseline, improvement.levels) == ("rment", "bc", 3)
    assert improvement.probability.value == 1.0


def test_costs_references_and_provenance(suite_rows) -> None:
    leaderboard = aggregate(parse_rows(suite_rows, "t"), reference_learner="rment", reps=REPS)
    rment = next(c for c in leaderboard.costs if c.learner == "rment")
    # 3 runs at level 0 (0 steps), 6 at 2 corrupted (200), 6 at 4 corrupted (400).
    assert rment.runs == 15
    assert rment.env_steps_mean == pytest.approx(240.0)
    assert rment.env_steps_max == 400
    assert rment.fit_seconds_max == 2.5
    # Job CPU is twice the fit time in these rows: 3 runs at 1 s, 12 at 0.5 + seed.
    assert rment.cpu_seconds_mean == pytest.approx(2 * (3 * 1.0 + 4 * (0.5 + 1.5 + 2.5)) / 15)
    (reference,) = leaderboard.references
    assert reference.random == pytest.approx(-200.0)
    assert reference.expert == pytest.approx(-100.0)
    assert leaderboard.versions == {"numpy": ("1.26.4",), "python": ("3.11.2",)}
    assert [i.label for i in leaderboard.learners] == ["bc", "rment"]
    assert leaderboard.seeds == (0, 1, 2)
    assert (leaderboard.runs, leaderboard.failed) == (30, 0)


def test_a_label_rerun_in_part_lists_every_version_of_its_rows(suite_rows) -> None:
    rows = [dict(r) for r in suite_rows]
    rment = [r for r in rows if r["label"] == "rment"]
    # The rows rerun with a newer version replace some old ones; the rest stand.
    for row in rment[: len(rment) // 3]:
        row["learner_version"] = "0.10.0"
    leaderboard = aggregate(parse_rows(rows, "t"), reference_learner="rment", reps=REPS)
    versions = {i.label: i.versions for i in leaderboard.learners}
    assert versions == {"bc": ("0.1.0",), "rment": ("0.1.0", "0.10.0")}


def test_a_new_learner_leaves_other_intervals_unchanged(suite_rows, make_row) -> None:
    before = _board(
        aggregate(parse_rows(suite_rows, "t"), reference_learner="rment", reps=REPS), "random"
    )
    extra = [make_row(label="fem", seed=s, normalized=0.3 * s) for s in range(3)]
    after = _board(
        aggregate(parse_rows([*suite_rows, *extra], "t"), reference_learner="rment", reps=REPS),
        "random",
    )
    assert after.cells[("bc", Level(4, 2))] == before.cells[("bc", Level(4, 2))]
    assert after.scores["rment"] == before.scores["rment"]
    # fem ran only at share 0: no score, ranked last.
    assert math.isnan(after.scores["fem"].value)
    assert after.learners[-1] == "fem"


def test_rows_of_several_suites_are_refused(make_row) -> None:
    rows = [make_row(suite="a"), make_row(suite="b")]
    with pytest.raises(ValueError, match=re.escape("several suites (a, b); make one leaderboard")):
        aggregate(parse_rows(rows, "t"), reference_learner="rment")


def test_no_rows_is_an_error() -> None:
    with pytest.raises(ValueError, match=re.escape("No result rows to make a leaderboard from.")):
        aggregate([], reference_learner="rment")
