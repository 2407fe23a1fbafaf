from __future__ import annotations

import csv
import json
import re
import sqlite3
import subprocess
import sys

import pytest

from harness.cli import main
from harness.sweep.jobs import Job
from harness.sweep.row import COLUMN_NAMES, DOCUMENTED_COLUMNS, failed_row, now, to_json
from harness.sweep.store import (
    ResultsStore,
    StoreCorruptedError,
    StoreError,
    StoreLockedError,
    read_rows,
)


def job(seed=0):
    return Job("s", "gridworld", "fake", "sweep-fake", {}, "none", {}, 3, 0, seed, 2, 0)


def ok_row(seed=0, mean=-8.0):
    row = failed_row(job(seed), "", started_at=now())
    row.update(status="ok", traceback=None, mean_return=mean, episode_returns=to_json([mean]))
    return row


def test_rows_round_trip_and_ok_rows_are_never_replaced(tmp_path):
    path = tmp_path / "deep" / "s.sqlite"
    with ResultsStore.open(path, write=True) as store:
        assert store.statuses() == {}
        assert store.write(failed_row(job(0), "Traceback: boom", started_at=now()))
        assert store.write(ok_row(1))
        assert store.statuses() == {job(0).key: "failed", job(1).key: "ok"}
        # A retried job replaces its failed row; a successful row stays.
        assert store.write(ok_row(0, mean=-9.0))
        assert not store.write(ok_row(1, mean=-100.0))
    rows = read_rows(path)
    assert [(r["seed"], r["status"], r["mean_return"], r["episode_returns"]) for r in rows] == [
        (0, "ok", -9.0, [-9.0]),
        (1, "ok", -8.0, [-8.0]),
    ]
    assert rows[0]["learner_options"] == {} and rows[0]["share"] == 0.0
    assert json.loads(read_rows(path, decode=False)[0]["episode_returns"]) == [-9.0]
    with sqlite3.connect(path) as c:
        assert c.execute("PRAGMA journal_mode").fetchone() == ("wal",)


def test_export_writes_every_column(tmp_path):
    path = tmp_path / "s.sqlite"
    with ResultsStore.open(path, write=True) as store:
        store.write(ok_row(0))
        store.write(
            failed_row(
                job(1), "Traceback (most recent call last):\nValueError: x", started_at=now()
            )
        )
        assert store.export_csv(tmp_path / "out" / "rows.csv") == 2
    with (tmp_path / "out" / "rows.csv").open() as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    # The one CSV writer's order (harness.sweep.row.rows_csv): the shared format's
    # columns, then the later ones alphabetically.
    later = sorted(set(COLUMN_NAMES) - set(DOCUMENTED_COLUMNS))
    assert tuple(reader.fieldnames) == (*DOCUMENTED_COLUMNS, *later)
    assert sorted((r["seed"], r["status"], r["mean_return"]) for r in rows) == [
        ("0", "ok", "-8.0"),
        ("1", "failed", ""),
    ]
    by_seed = {r["seed"]: r for r in rows}
    assert by_seed["1"]["traceback"].endswith("ValueError: x")
    assert json.loads(by_seed["0"]["versions"])["harness"] == "0.1.0"


def test_a_copy_taken_while_the_sweep_writes_holds_its_rows_and_needs_no_wal(tmp_path):
    path, out = tmp_path / "live.sqlite", tmp_path / "snap" / "copy.sqlite"
    with ResultsStore.open(path, write=True) as writer:
        writer.write(ok_row(0))
        writer.write(ok_row(1))
        with ResultsStore.open(path) as reader:
            assert reader.copy_to(out) == 2
        assert read_rows(out) == read_rows(path)
        writer.write(ok_row(2))
        # The committed snapshot is refreshed in place: an older copy is a store.
        assert main(["results", "copy", "--store", str(path), "--out", str(out)]) == 0
    assert [r["seed"] for r in read_rows(out)] == [0, 1, 2]
    with sqlite3.connect(out) as c:
        assert c.execute("PRAGMA journal_mode").fetchone() == ("delete",)
    assert sorted(p.name for p in out.parent.iterdir()) == ["copy.sqlite"]


def test_a_copy_never_replaces_a_file_that_is_not_a_store(tmp_path, capsys):
    path, notes = tmp_path / "live.sqlite", tmp_path / "notes.txt"
    with ResultsStore.open(path, write=True) as writer:
        writer.write(ok_row(0))
    notes.write_text("my thesis notes\n")
    assert main(["results", "copy", "--store", str(path), "--out", str(notes)]) == 2
    assert f"{notes} is not a SQLite database" in capsys.readouterr().err
    assert notes.read_text() == "my thesis notes\n"
    assert main(["results", "copy", "--store", str(path), "--out", str(path)]) == 2
    assert "is the store being copied" in capsys.readouterr().err
    live = tmp_path / "other.sqlite"
    with ResultsStore.open(live, write=True) as other:
        other.write(ok_row(5))
        assert main(["results", "copy", "--store", str(path), "--out", str(live)]) == 2
        assert "is being written by a sweep" in capsys.readouterr().err
    assert [r["seed"] for r in read_rows(live)] == [5]
    assert [r["seed"] for r in read_rows(path)] == [0]


def test_a_file_that_is_not_sqlite_is_refused_and_untouched(tmp_path):
    path = tmp_path / "notes.sqlite"
    path.write_bytes(b"my thesis notes\n" * 100)
    before = path.read_bytes()
    for write in (True, False):
        with pytest.raises(
            StoreCorruptedError, match=re.escape(f"{path} is not a SQLite database")
        ):
            ResultsStore(path, write=write)
    assert path.read_bytes() == before


def test_a_damaged_store_is_refused_and_untouched(tmp_path):
    path = tmp_path / "s.sqlite"
    with ResultsStore.open(path, write=True) as store:
        for seed in range(50):
            store.write(ok_row(seed))
    with sqlite3.connect(path) as c:
        c.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    data = bytearray(path.read_bytes())
    data[100:] = b"\xff" * (len(data) - 100)  # keep the header, ruin every page
    path.write_bytes(bytes(data))
    with pytest.raises(StoreCorruptedError, match=re.escape(f"{path} is damaged or not a harness")):
        ResultsStore(path, write=True)
    assert path.read_bytes() == bytes(data)


def test_another_programs_database_is_refused(tmp_path):
    path = tmp_path / "other.db"
    with sqlite3.connect(path) as c:
        c.execute("CREATE TABLE people (name TEXT)")
    before = path.read_bytes()
    with pytest.raises(
        StoreCorruptedError, match=re.escape("it is a SQLite database with other tables (people)")
    ):
        ResultsStore(path, write=True)
    assert path.read_bytes() == before


def test_a_store_locked_by_another_process_is_refused_and_untouched(tmp_path):
    path = tmp_path / "s.sqlite"
    with ResultsStore.open(path, write=True) as store:
        store.write(ok_row(0))
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sqlite3, sys, time\n"
            f"c = sqlite3.connect({str(path)!r}, isolation_level=None)\n"
            "c.execute('BEGIN EXCLUSIVE'); print('locked', flush=True); sys.stdin.read()",
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline() == "locked\n"
        before = path.read_bytes()
        with pytest.raises(
            StoreLockedError, match=re.escape(f"{path} is locked by another process")
        ):
            ResultsStore(path, write=True)
        assert path.read_bytes() == before
    finally:
        holder.communicate("")
    assert [r["seed"] for r in read_rows(path)] == [0]


def test_two_writers_are_refused(tmp_path):
    path = tmp_path / "s.sqlite"
    with ResultsStore.open(path, write=True):
        with pytest.raises(StoreLockedError, match="is being written by another sweep"):
            ResultsStore(path, write=True)
        assert read_rows(path) == []  # readers are welcome
    with ResultsStore.open(path, write=True):
        pass


def test_reading_a_missing_store(tmp_path):
    with pytest.raises(
        StoreError, match=re.escape(f"No results store at {tmp_path / 'x.sqlite'}.")
    ):
        read_rows(tmp_path / "x.sqlite")
