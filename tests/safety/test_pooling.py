"""The leaderboard never pools rows of one label that ran with different settings."""

from __future__ import annotations

import re

import pytest

from harness.cli import main
from harness.leaderboard.aggregate import MixedSettingsError, aggregate
from harness.leaderboard.rows import parse_rows
from harness.sweep.row import rows_csv


@pytest.fixture
def make_row():
    from tests.leaderboard.conftest import row

    return row


def test_rows_of_one_label_with_different_options_are_not_pooled(
    suite_rows, make_row, tmp_path, capsys
) -> None:
    stale = [
        make_row(label="bc", seed=seed, normalized=0.5, learner_options={"l2": 0.1})
        for seed in (7, 8)
    ]
    path = tmp_path / "rows.csv"
    path.write_text(rows_csv([*suite_rows, *stale]))
    assert main(["leaderboard", "--rows", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert re.search(
        r"The rows of label 'bc' on mountaincar were run with different settings "
        r'\(learner_options \{"l2":0.1\} vs \{\}\); pooling them would mix two experiments',
        err,
    )
    assert not (tmp_path / "out").exists()


def test_rows_with_different_eval_episodes_are_not_pooled(suite_rows) -> None:
    rows = [dict(r, eval_episodes=10 if r["seed"] == 0 else 50) for r in suite_rows]
    with pytest.raises(MixedSettingsError, match=re.escape("eval_episodes 10 vs 50")):
        aggregate(parse_rows(rows, "rows"), reference_learner="rment")


def test_rows_with_different_corruption_options_are_not_pooled(suite_rows) -> None:
    rows = [
        dict(r, corruption_options='{"p": 0.5}' if r["seed"] == 0 else "{}")
        if r["corruption"] == "random"
        else r
        for r in suite_rows
    ]
    with pytest.raises(MixedSettingsError, match=re.escape("corruption 'random' on mountaincar")):
        aggregate(parse_rows(rows, "rows"), reference_learner="rment")
