"""The committed leaderboards are exactly what the project's commands make from their rows."""

from __future__ import annotations

from pathlib import Path

import pytest

from harness.cli.commands.leaderboard import default_reference_of, missing_jobs_of
from harness.leaderboard import report
from harness.leaderboard.rows import read_csv

LEADERBOARDS = Path(__file__).resolve().parents[2] / "leaderboards"
#: Files beside a leaderboard that another command writes (benchmarks/rment_gridworld.py).
NOT_GENERATED = {"gridworld_paper.json", "gridworld_paper.md"}


def _committed() -> list[Path]:
    return sorted(path.parent for path in LEADERBOARDS.glob(f"*/{report.ROWS_FILE}"))


def test_the_quick_paper_continuous_and_robust_leaderboards_are_committed() -> None:
    committed = _committed()
    for name in ("quick", "paper", "continuous", "robust"):
        assert LEADERBOARDS / name in committed


@pytest.mark.parametrize("folder", _committed(), ids=lambda path: path.name)
def test_committed_leaderboard_regenerates_byte_for_byte(folder: Path) -> None:
    rows = read_csv(folder / report.ROWS_FILE)
    # As `harness leaderboard` chooses it: the shipped suite's reference if it has rows.
    reference, is_default = default_reference_of(rows)
    files = report.render(
        rows,
        source=str(folder / report.ROWS_FILE),
        reference_learner=reference,
        reference_is_default=is_default,
        missing_jobs=missing_jobs_of(rows),
    )
    on_disk = sorted(
        str(p.relative_to(folder))
        for p in folder.rglob("*")
        if p.is_file() and p.name not in NOT_GENERATED
    )
    assert on_disk == sorted(files)
    for name, content in files.items():
        assert (folder / name).read_bytes() == content, f"{folder.name}/{name} differs"
