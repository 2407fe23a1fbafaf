"""Markdown, CSV and JSON renderings of leaderboard numbers."""

from __future__ import annotations

import csv
import io
import json

import pytest

from harness.leaderboard import records, tables
from harness.leaderboard.aggregate import aggregate
from harness.leaderboard.boards import Level
from harness.leaderboard.rows import parse_rows
from harness.leaderboard.stats import Interval

REPS = 300


@pytest.fixture
def leaderboard(suite_rows):
    return aggregate(parse_rows(suite_rows, "t"), reference_learner="rment", reps=REPS)


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (-110.234, "-110.2"),
        (0.94123, "0.9412"),
        (12345.6, "12346"),
        (0.0, "0"),
        (float("nan"), "—"),
    ],
)
def test_raw_returns_keep_four_significant_digits(value, text) -> None:
    assert tables.fmt_return(value) == text


def test_interval_and_share_formats() -> None:
    assert tables.fmt_interval(Interval(0.931, 0.8549, 1.0)) == "0.93 [0.85, 1.00]"
    assert tables.fmt_interval(Interval(float("nan"), float("nan"), float("nan"))) == "—"
    assert tables.fmt_share(Level(10, 2)) == "17% (2/12)"


def test_markdown_table_escapes_pipes() -> None:
    assert (
        tables.markdown_table(["a", "b"], [["x|y", "1"]]) == "| a | b |\n|---|---|\n| x\\|y | 1 |\n"
    )


def test_returns_table_has_ranked_learners_levels_and_cells(leaderboard) -> None:
    board = next(b for b in leaderboard.boards if b.corruption == "action-flip")
    lines = tables.returns_markdown(board).splitlines()
    assert lines[0] == "| learner | robustness (0-0.5) | 0% (0/4) | 33% (2/6) | 50% (4/8) |"
    assert lines[2].startswith("| `rment` | 0.95 [")
    assert lines[3].startswith("| `bc` | 0.55 [")
    # BC at share 1/2: IQM 0.2 of 3 seeds, raw return -200 + 100 * 0.2.
    assert lines[3].endswith(" N=3<br>R -180.0 |")
    assert "0.20 [" in lines[3].split(" | ")[-1]


def test_failed_runs_show_in_the_cell(suite_rows, make_row) -> None:
    failed = make_row(label="bc", corruption="random", n_corrupted=4, seed=3, status="failed")
    board = aggregate(
        parse_rows([*suite_rows, failed], "t"), reference_learner="rment", reps=REPS
    ).boards[1]
    assert "N=3, 1 failed<br>" in tables.returns_markdown(board)


def test_summary_links_boards_and_bolds_the_best(leaderboard) -> None:
    links = [f"boards/{s}.md" for s in tables.board_slugs(leaderboard.boards)]
    lines = tables.summary_markdown(leaderboard, links).splitlines()
    assert lines[0] == "| env | corruption | best | robustness [95% CI] | `bc` | `rment` |"
    assert lines[2].startswith(
        "| mountaincar | [action-flip](boards/mountaincar--action-flip.md) | `rment` | 0.95 ["
    )
    assert lines[2].endswith("| 0.55 | **0.95** |")


def test_board_slugs_add_clean_counts_only_when_needed(suite_rows, make_row) -> None:
    extra = [
        make_row(label="bc", n_clean=8, corruption="random", n_corrupted=k, seed=0)
        for k in (0, 4, 8)
    ]
    leaderboard = aggregate(
        parse_rows([*suite_rows, *extra], "t"), reference_learner="rment", reps=REPS
    )
    assert tables.board_slugs(leaderboard.boards) == [
        "mountaincar--action-flip",
        "mountaincar--random--4clean",
        "mountaincar--random--8clean",
    ]


def test_csv_files_hold_every_number_rounded(leaderboard) -> None:
    make_records, header = records.CSV_FILES["cells.csv"]
    text = records.records_csv(make_records(leaderboard), header)
    parsed = list(csv.DictReader(io.StringIO(text)))
    # 2 boards x 2 learners x 3 levels.
    assert len(parsed) == 12
    first = parsed[0]
    assert (first["env"], first["corruption"], first["learner"], first["n_corrupted"]) == (
        "mountaincar",
        "action-flip",
        "rment",
        "0",
    )
    assert first["iqm"] == "1.0" and first["seeds"] == "[0, 1, 2]"
    make_records, header = records.CSV_FILES["detection.csv"]
    detection = records.records_csv(make_records(leaderboard), header).splitlines()
    # Nothing is corrupted or dropped at share 0: every metric is undefined (empty).
    assert detection[1] == "mountaincar,action-flip,4,0,0.0,rment,3,,,"
    assert detection[2] == "mountaincar,action-flip,4,2,0.333333,rment,3,1.0,0.833333,0.9"


def test_json_holds_boards_records_and_provenance(leaderboard) -> None:
    document = json.loads(records.leaderboard_json(leaderboard))
    assert document["suite"] == "test"
    assert document["references"] == [{"env": "mountaincar", "random": -200.0, "expert": -100.0}]
    assert [b["ranking"] for b in document["boards"]] == [["rment", "bc"], ["rment", "bc"]]
    assert len(document["cells"]) == 12
    assert document["improvement"][0]["probability"] == 1.0
    assert document["scores"][0] == {
        "env": "mountaincar",
        "corruption": "action-flip",
        "n_clean": 4,
        "rank": 1,
        "learner": "rment",
        "robustness": 0.95,
        "ci_low": document["scores"][0]["ci_low"],
        "ci_high": document["scores"][0]["ci_high"],
    }
