"""`harness bench`: a suite run into a store, then its leaderboard, in one command."""

from __future__ import annotations

from pathlib import Path

from harness.cli import main
from harness.leaderboard.rows import read_csv

TINY_SUITE = """\
name = "tiny"
envs = ["gridworld"]
corruptions = ["action-flip"]
n_clean = 2
n_corrupted = [0, 2]
seeds = [0]
eval_episodes = 2

[learners.bc]
n_batches = 20
check_every = 10
"""


def test_bench_runs_the_suite_and_writes_its_leaderboard(tmp_path: Path) -> None:
    suite = tmp_path / "tiny.toml"
    suite.write_text(TINY_SUITE)
    store, out = tmp_path / "tiny.sqlite", tmp_path / "board"
    args = ["bench", "--suite", str(suite), "--store", str(store), "--out", str(out)]
    assert main([*args, "--workers", "1", "--no-progress"]) == 0
    rows = read_csv(out / "rows.csv")
    assert sorted((r["corruption"], r["n_corrupted"]) for r in rows) == [
        ("action-flip", "2"),
        ("none", "0"),
    ]
    assert (out / "boards" / "gridworld--action-flip.md").is_file()
    readme = (out / "README.md").read_text()
    assert readme.startswith("# Leaderboard: suite `tiny`")

    # Editing the suite leaves the old rows in the store, but not in the leaderboard.
    suite.write_text(TINY_SUITE.replace("seeds = [0]", "seeds = [1]"))
    assert main([*args, "--workers", "1", "--no-progress"]) == 0
    assert {r["seed"] for r in read_csv(out / "rows.csv")} == {"1"}


def test_bench_reports_a_bad_suite(tmp_path: Path, capsys) -> None:
    assert main(["bench", "--suite", str(tmp_path / "missing.toml")]) == 2
    assert f"Suite file '{tmp_path / 'missing.toml'}' does not exist." in capsys.readouterr().err


def test_leaderboard_reference_flag_names_the_compared_learner(tmp_path) -> None:
    from harness.cli import main

    rows = Path(__file__).parents[2] / "leaderboards" / "quick" / "rows.csv"
    assert (
        main(
            ["leaderboard", "--rows", str(rows), "--out", str(tmp_path / "lb"), "--reference", "bc"]
        )
        == 0
    )
    readme = (tmp_path / "lb" / "README.md").read_text()
    assert "Probability of improvement of bc" in readme
    assert "--reference bc --out ." in readme
    lines = (tmp_path / "lb" / "improvement.csv").read_text().splitlines()[1:]
    assert lines and all(line.split(",")[3] == "bc" for line in lines)
