"""benchmarks/replace_rows.py: store rows replace CSV rows by job key, or are added with --add."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

_SCRIPT = Path(__file__).parents[2] / "benchmarks" / "replace_rows.py"
_spec = importlib.util.spec_from_file_location("replace_rows", _SCRIPT)
replace_rows = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(replace_rows)


def _row(key: str, learner: str, value: float, status: str = "ok") -> dict:
    return {"job_key": key, "learner": learner, "mean_return": value, "status": status}


OLD = [_row("a", "bc", 1.0), _row("b", "rment", 2.0), _row("c", "bc", 3.0)]


def test_rows_with_a_known_key_are_replaced_in_place() -> None:
    rows = replace_rows.replace(OLD, [_row("c", "bc", 30.0)], allow_failed=False)
    assert rows == [_row("a", "bc", 1.0), _row("b", "rment", 2.0), _row("c", "bc", 30.0)]


def test_rows_of_new_jobs_are_an_error_unless_added() -> None:
    new = [_row("d", "rpil", 4.0), _row("a", "bc", 10.0), _row("e", "bcnd", 5.0)]
    with pytest.raises(SystemExit, match="2 store rows have no row in the CSV, e.g. d"):
        replace_rows.replace(OLD, new, allow_failed=False)
    rows = replace_rows.replace(OLD, new, allow_failed=False, add=True)
    assert [(r["job_key"], r["mean_return"]) for r in rows] == [
        ("a", 10.0), ("b", 2.0), ("c", 3.0), ("d", 4.0), ("e", 5.0),
    ]  # fmt: skip


def test_failed_store_rows_are_refused() -> None:
    with pytest.raises(SystemExit, match="1 store rows failed"):
        replace_rows.replace(OLD, [_row("d", "ileed", 0.0, "failed")], allow_failed=False, add=True)
