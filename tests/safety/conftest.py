from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from harness import demos, plugins


@pytest.fixture(scope="session")
def grid_demos():
    return demos.generate(plugins.get_env("gridworld"), 3, seed=0)


@pytest.fixture
def grid_dir(tmp_path, grid_demos) -> Path:
    return demos.save(grid_demos, tmp_path / "grid")


def vouch_for_files(root: Path) -> None:
    """Make meta.json list the digests of the files now under trajectories/, as an attacker can."""
    meta = json.loads((root / "meta.json").read_text())
    base = root / "trajectories"
    files = [base] if base.is_file() else sorted(p for p in base.rglob("*") if p.is_file())
    meta["files"] = {
        p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest() for p in files
    }
    (root / "meta.json").write_text(json.dumps(meta))


class Payload:
    """Unpickling this creates ``marker``: proof that loading ran the file's code."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


@pytest.fixture
def suite_rows():
    from tests.leaderboard.conftest import small_suite

    return small_suite()


@pytest.fixture
def rows_file(suite_rows, tmp_path) -> Path:
    from harness.sweep.row import rows_csv

    path = tmp_path / "input" / "rows.csv"
    path.parent.mkdir()
    path.write_text(rows_csv(suite_rows))
    return path
