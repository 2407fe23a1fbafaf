"""Reading result rows from a store or a CSV export, and writing them back canonically."""

from __future__ import annotations

import csv
import io
import math
import re

import pytest

from harness.leaderboard import rows
from harness.leaderboard.rows import RowError
from harness.sweep.row import rows_csv


def _as_csv_row(raw: dict) -> dict[str, str]:
    """The row as `harness results export` writes it: every value a string."""
    return {k: "" if v is None else str(v) for k, v in raw.items()}


def test_parse_row_reads_typed_values(make_row) -> None:
    run = rows.parse_row(
        _as_csv_row(make_row(label="rment-auto", learner="rment", n_corrupted=2, normalized=0.5)),
        "rows.csv, row 1",
    )
    assert (run.label, run.learner, run.n_clean, run.n_corrupted) == ("rment-auto", "rment", 4, 2)
    assert run.share == pytest.approx(1 / 3)
    assert run.ok and run.normalized_return == 0.5 and run.mean_return == -150.0
    assert run.episodes == 5
    assert run.versions == {"numpy": "1.26.4", "python": "3.11.2"}
    assert math.isnan(run.precision)


def test_failed_row_has_no_return(make_row) -> None:
    run = rows.parse_row(_as_csv_row(make_row(status="failed")), "x")
    assert not run.ok
    assert math.isnan(run.mean_return) and math.isnan(run.normalized_return)


def test_missing_share_is_computed_from_the_counts(make_row) -> None:
    raw = make_row(n_corrupted=4)
    del raw["share"]
    assert rows.parse_row(raw, "x").share == 0.5


def test_label_defaults_to_the_learner_name(make_row) -> None:
    raw = make_row(label="fem")
    del raw["label"]
    assert rows.parse_row(raw, "x").label == "fem"


def test_errors_name_the_source_row_and_column(make_row) -> None:
    with pytest.raises(
        RowError, match=re.escape("rows.csv, row 7: column 'n_clean' holds 'ten', which is not")
    ):
        rows.parse_row(_as_csv_row(make_row()) | {"n_clean": "ten"}, "rows.csv, row 7")
    raw = make_row()
    del raw["env"]
    with pytest.raises(
        RowError, match=re.escape("rows.csv, row 2: missing required column(s) env.")
    ):
        rows.parse_row(raw, "rows.csv, row 2")
    with pytest.raises(RowError, match=re.escape("column 'status' is 'done'; expected 'ok'")):
        rows.parse_row(make_row(status="done"), "x")
    with pytest.raises(RowError, match=re.escape("column 'weights' holds '[0.5,'")):
        rows.parse_row(make_row(weights=None) | {"weights": "[0.5,"}, "x")


def test_duplicate_job_keys_are_an_error(make_row) -> None:
    with pytest.raises(RowError, match=re.escape("store.sqlite: job_key 'k' appears twice.")):
        rows.parse_rows([make_row(job_key="k"), make_row(job_key="k", seed=1)], "store.sqlite")


def test_rows_csv_is_sorted_and_round_trips(make_row, tmp_path) -> None:
    raw = [make_row(seed=1), make_row(seed=0, normalized=0.123456789)]
    text = rows_csv(raw)
    header = next(csv.reader(io.StringIO(text)))
    assert header[: len(rows.COLUMNS)] == list(rows.COLUMNS)
    assert header[len(rows.COLUMNS) :] == sorted(set(raw[0]) - set(rows.COLUMNS))
    path = tmp_path / "rows.csv"
    path.write_text(text)
    again = rows.read_csv(path)
    assert [r["seed"] for r in again] == ["0", "1"]
    assert again[0]["normalized_return"] == "0.123456789"
    assert rows_csv(again) == text


def test_read_csv_rejects_a_file_without_the_columns(tmp_path) -> None:
    path = tmp_path / "other.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(RowError, match=re.escape(f"{path}: the header lacks required column(s)")):
        rows.read_csv(path)


def test_read_store_returns_the_stored_rows(make_row, tmp_path) -> None:
    from harness.sweep.store import ResultsStore

    path = tmp_path / "store.sqlite"
    with ResultsStore.open(path, write=True) as store:
        store.write(make_row(seed=0))
        store.write(make_row(seed=1, normalized=0.5))
    runs = rows.parse_rows(rows.read_store(path), str(path))
    assert [(r.seed, r.normalized_return) for r in runs] == [(0, 1.0), (1, 0.5)]
    assert rows.suites_of(rows.read_store(path)) == ["test"]
