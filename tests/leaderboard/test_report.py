"""The leaderboard directory and `harness leaderboard`: same rows, same bytes."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from harness.cli import main
from harness.leaderboard import report
from harness.sweep.row import rows_csv
from harness.sweep.store import ResultsStore

EXPECTED_FILES = [
    ".harness-leaderboard",
    "README.md",
    # Two corruptions: the mean over both boards (harness.leaderboard.across).
    "across.csv",
    "boards/mountaincar--action-flip.md",
    "boards/mountaincar--random.md",
    "cells.csv",
    "cost.csv",
    "cost.md",
    "detection.csv",
    "detection.md",
    "improvement.csv",
    "improvement.md",
    "leaderboard.json",
    "plots/mountaincar--action-flip.png",
    "plots/mountaincar--random.png",
    "rows.csv",
    "scores.csv",
]


def _tree(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


@pytest.fixture
def rows_file(suite_rows, tmp_path) -> Path:
    path = tmp_path / "input" / "rows.csv"
    path.parent.mkdir()
    path.write_text(rows_csv(suite_rows))
    return path


def test_render_lists_every_file_and_is_deterministic(suite_rows) -> None:
    files = report.render(suite_rows, reference_learner="rment")
    assert list(files) == EXPECTED_FILES
    assert report.render(list(reversed(suite_rows)), reference_learner="rment") == files


def test_readme_states_commands_normalization_budgets_and_versions(suite_rows) -> None:
    readme = report.render(suite_rows, reference_learner="rment")["README.md"].decode()
    assert readme.startswith("# Leaderboard: suite `test`\n")
    # "test" is not a shipped suite, so the command names a suite file.
    assert '`harness bench --suite SUITE.toml` (the suite file with `name = "test"`)' in readme
    assert "`harness leaderboard --rows rows.csv --out .`" in readme
    assert "| mountaincar | -200.0 | -100.0 |" in readme
    assert "(R - R_random) / (R_expert - R_random)" in readme
    assert "- Environment-step budget of interactive learners: mountaincar 0" in readme
    assert "| numpy | 1.26.4 |" in readme
    assert "[plot](plots/mountaincar--random.png)" in readme
    assert "[Detection of corrupted demonstrations](detection.md)" in readme


def test_readme_names_a_shipped_suite_by_name(suite_rows) -> None:
    rows = [{**row, "suite": "quick"} for row in suite_rows]
    readme = report.render(rows, reference_learner="rment")["README.md"].decode()
    assert "`harness bench --suite quick` runs the suite" in readme


def test_cli_writes_a_directory_that_regenerates_byte_for_byte(rows_file, tmp_path) -> None:
    first, second = tmp_path / "first", tmp_path / "second"
    assert main(["leaderboard", "--rows", str(rows_file), "--out", str(first)]) == 0
    assert [name for name in _tree(first)] == EXPECTED_FILES
    assert (first / "rows.csv").read_bytes() == rows_file.read_bytes()
    assert main(["leaderboard", "--rows", str(first / "rows.csv"), "--out", str(second)]) == 0
    assert _tree(second) == _tree(first)


def test_store_and_its_csv_export_give_the_same_leaderboard(suite_rows, tmp_path) -> None:
    store = tmp_path / "store.sqlite"
    with ResultsStore.open(store, write=True) as writer:
        for row in suite_rows:
            writer.write(row)
        writer.export_csv(tmp_path / "export.csv")
    assert main(["leaderboard", "--store", str(store), "--out", str(tmp_path / "a")]) == 0
    assert (
        main(["leaderboard", "--rows", str(tmp_path / "export.csv"), "--out", str(tmp_path / "b")])
        == 0
    )
    assert _tree(tmp_path / "a") == _tree(tmp_path / "b")


def test_several_suites_need_a_choice(suite_rows, make_row, tmp_path, capsys) -> None:
    path = tmp_path / "rows.csv"
    path.write_text(rows_csv([*suite_rows, make_row(suite="other")]))
    assert main(["leaderboard", "--rows", str(path), "--out", str(tmp_path / "x")]) == 2
    assert re.search(
        re.escape(f"{path} holds rows of several suites (other, test); choose one with --suite."),
        capsys.readouterr().err,
    )
    assert (
        main(["leaderboard", "--rows", str(path), "--suite", "test", "--out", str(tmp_path / "y")])
        == 0
    )
    assert (
        main(["leaderboard", "--rows", str(path), "--suite", "nope", "--out", str(tmp_path / "z")])
        == 2
    )
    assert "has no rows of suite 'nope'; it has other, test." in capsys.readouterr().err


def test_a_subset_of_labels_is_a_leaderboard_of_its_own(suite_rows, rows_file, tmp_path, capsys):
    out = tmp_path / "bc-only"
    flags = ["leaderboard", "--rows", str(rows_file), "--out", str(out)]
    assert main([*flags, "--labels", " bc,"]) == 0
    kept = [row for row in suite_rows if row["label"] == "bc"]
    assert 0 < len(kept) < len(suite_rows)
    assert (out / "rows.csv").read_text() == rows_csv(kept)
    document = json.loads((out / "leaderboard.json").read_text())
    assert [learner["label"] for learner in document["learners"]] == ["bc"]
    # Its rows.csv regenerates it without the flag, byte for byte.
    again = tmp_path / "again"
    assert main(["leaderboard", "--rows", str(out / "rows.csv"), "--out", str(again)]) == 0
    assert _tree(again) == _tree(out)

    capsys.readouterr()
    assert main([*flags[:-1], str(tmp_path / "x"), "--labels", "bc,nope,rment"]) == 2
    assert (
        f"--labels: {rows_file} has no rows of label nope; it has bc, rment."
        in capsys.readouterr().err
    )
    assert not (tmp_path / "x").exists()
    assert main([*flags[:-1], str(tmp_path / "y"), "--labels", ","]) == 2
    assert "has no rows of label (none given)" in capsys.readouterr().err


def test_missing_rows_file_is_a_clear_error(tmp_path, capsys) -> None:
    assert main(["leaderboard", "--rows", str(tmp_path / "none.csv"), "--out", str(tmp_path)]) == 2
    assert f"No rows CSV at {tmp_path / 'none.csv'}." in capsys.readouterr().err


def test_stale_board_files_are_removed(rows_file, tmp_path) -> None:
    out = tmp_path / "out"
    assert main(["leaderboard", "--rows", str(rows_file), "--out", str(out)]) == 0
    # A board an earlier write listed in the marker, whose rows are gone now.
    marker = json.loads((out / ".harness-leaderboard").read_text())
    marker["files"].append("plots/old--board.png")
    (out / ".harness-leaderboard").write_text(json.dumps(marker))
    (out / "plots" / "old--board.png").write_bytes(b"old")
    assert main(["leaderboard", "--rows", str(rows_file), "--out", str(out)]) == 0
    assert not (out / "plots" / "old--board.png").exists()


def test_the_reference_learner_is_a_parameter_not_rment(suite_rows) -> None:
    # A plugin author compares their learner with the others: any learner can be the reference.
    files = report.render(suite_rows, reference_learner="bc")
    assert "Probability of improvement of bc" in files["README.md"].decode()
    improvement = files["improvement.csv"].decode().splitlines()
    assert len(improvement) > 1
    assert all(
        line.split(",")[improvement[0].split(",").index("learner")] == "bc"
        for line in improvement[1:]
    )
    # Not the suite's own reference: the regeneration command names it.
    named = report.render(suite_rows, reference_learner="bc", reference_is_default=False)
    assert "--reference bc --out ." in named["README.md"].decode()
