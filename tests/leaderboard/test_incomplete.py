"""A leaderboard of an unfinished sweep, or of some labels only, says which jobs it lacks."""

from __future__ import annotations

from pathlib import Path

from harness.cli import main
from harness.cli.commands.leaderboard import missing_jobs_of
from harness.leaderboard.rows import read_csv
from harness.sweep import suites
from harness.sweep.jobs import SpecError
from harness.sweep.row import rows_csv

QUICK_ROWS = Path(__file__).resolve().parents[2] / "leaderboards" / "quick" / "rows.csv"


def test_a_complete_suite_lacks_nothing() -> None:
    assert missing_jobs_of(read_csv(QUICK_ROWS)) == {}
    assert "Incomplete" not in (QUICK_ROWS.parent / "README.md").read_text()


def test_missing_jobs_are_counted_by_label_and_stated(tmp_path) -> None:
    rows = read_csv(QUICK_ROWS)
    dropped_bc = next(row["job_key"] for row in rows if row["label"] == "bc")
    kept = [row for row in rows if row["label"] != "fem" and row["job_key"] != dropped_bc]
    # The quick suite by hand: 2 envs x 2 seeds x (1 clean + 2 corruptions x 2 levels) per label.
    assert missing_jobs_of(kept) == {"bc": 1, "fem": 2 * 2 * (1 + 2 * 2)}

    path = tmp_path / "rows.csv"
    path.write_text(rows_csv(kept))
    assert main(["leaderboard", "--rows", str(path), "--out", str(tmp_path / "board")]) == 0
    readme = (tmp_path / "board" / "README.md").read_text()
    assert (
        "**Incomplete.** The shipped suite `quick` has 21 jobs without a row here "
        "(`bc` 1, `fem` 20)"
    ) in readme


def test_rows_of_a_suite_that_is_not_shipped_lack_nothing() -> None:
    rows = [dict(row, suite="my-own") for row in read_csv(QUICK_ROWS)[:3]]
    assert missing_jobs_of(rows) == {}


def test_a_suite_whose_learner_is_not_installed_still_makes_a_board(monkeypatch) -> None:
    class Uninstalled:
        def jobs(self):
            raise SpecError("quick.toml: no learner 'rment' is registered")

    monkeypatch.setattr(suites, "load_suite", lambda name: Uninstalled())
    assert missing_jobs_of(read_csv(QUICK_ROWS)) == {}
