"""The leaderboard warns about an environment whose rows carry raw returns only."""

from __future__ import annotations

from harness.cli import main
from harness.sweep.row import rows_csv


def test_leaderboard_warns_about_an_env_without_normalized_returns(
    suite_rows, make_row, tmp_path, capsys
) -> None:
    raw_only = [
        make_row(env="plugin-env", seed=s, normalized=None, mean_return=5.0) for s in (0, 1)
    ]
    failed = make_row(env="mountaincar", label="fem", status="failed")
    path = tmp_path / "rows.csv"
    path.write_text(rows_csv([*suite_rows, *raw_only, failed]))

    assert main(["leaderboard", "--rows", str(path), "--out", str(tmp_path / "out")]) == 0

    assert capsys.readouterr().err == (
        "warning: environment 'plugin-env' has no reference returns (the rows carry raw "
        "returns only), so its normalized scores are missing; measure them with "
        "`harness expert references --env plugin-env`.\n"
    )
