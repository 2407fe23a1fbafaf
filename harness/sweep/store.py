"""The results store: one SQLite file holding one row per finished job.

The store is written by one process, the sweep's driver, in WAL mode so that
readers (``harness results export``, a leaderboard) never block it. Every
finished job is one transaction, so a driver killed at any instant leaves
every committed row intact and nothing half-written; rerunning the sweep
skips the jobs whose rows are there.

Opening never damages a file it does not understand: a file that is not a
SQLite database, a damaged database, or a database without the store's
marker table raises :class:`StoreCorruptedError` before anything is written,
and a store that another process is writing raises :class:`StoreLockedError`.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import sqlite3
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from harness.sweep.row import COLUMN_NAMES, COLUMNS, JSON_COLUMNS, rows_csv

#: Bumped when the table layout changes incompatibly.
FORMAT_VERSION = 1
_MARKER_TABLE = "harness_store"
_SQLITE_HEADER = b"SQLite format 3\x00"
#: How long opening waits for another writer before calling the store locked.
OPEN_TIMEOUT = 1.0
#: How long a write waits for a lock (a reader checkpointing the WAL, say).
WRITE_TIMEOUT = 30.0


class StoreError(Exception):
    """The results store cannot be used."""


class StoreCorruptedError(StoreError):
    """The file is not a results store, or is damaged; it was left untouched."""


class StoreLockedError(StoreError):
    """Another process is writing the store."""


def _check_header(path: Path) -> None:
    with path.open("rb") as f:
        head = f.read(len(_SQLITE_HEADER))
    if head and head != _SQLITE_HEADER:
        raise StoreCorruptedError(
            f"{path} is not a SQLite database (it starts with {head[:16]!r}), so it is not a "
            f"results store. It was left untouched; pass another --store path."
        )


def _is_locked(exc: sqlite3.Error) -> bool:
    text = str(exc).lower()
    return "locked" in text or "busy" in text


def _locked_error(path: Path, exc: sqlite3.Error) -> StoreLockedError:
    return StoreLockedError(
        f"{path} is locked by another process ({exc}). Another sweep or program is writing "
        f"it; wait for it to finish or pass another --store path."
    )


def _corrupted_error(path: Path, detail: str) -> StoreCorruptedError:
    return StoreCorruptedError(
        f"{path} is damaged or not a harness results store: {detail}. It was left "
        f"untouched; move it away or pass another --store path."
    )


def _validate(connection: sqlite3.Connection, path: Path) -> bool:
    """Check an opened database; return whether it is already a store (vs. empty)."""
    try:
        check = connection.execute("PRAGMA quick_check").fetchone()[0]
        tables = {r[0] for r in connection.execute("SELECT name FROM sqlite_master")}
    except sqlite3.OperationalError as exc:
        if _is_locked(exc):
            raise _locked_error(path, exc) from exc
        raise _corrupted_error(path, str(exc)) from exc
    except sqlite3.DatabaseError as exc:
        raise _corrupted_error(path, str(exc)) from exc
    if check != "ok":
        raise _corrupted_error(path, f"integrity check reports '{check}'")
    if not tables:
        return False
    if _MARKER_TABLE not in tables:
        raise _corrupted_error(
            path, f"it is a SQLite database with other tables ({', '.join(sorted(tables))})"
        )
    found = dict(connection.execute(f"SELECT key, value FROM {_MARKER_TABLE}"))
    if found.get("format_version") != str(FORMAT_VERSION):
        raise StoreCorruptedError(
            f"{path} is a results store of format version {found.get('format_version')}; this "
            f"harness reads version {FORMAT_VERSION}. It was left untouched."
        )
    columns = [r[1] for r in connection.execute("PRAGMA table_info(results)")]
    if columns != list(COLUMN_NAMES):
        raise _corrupted_error(path, f"its results table has the columns {columns}")
    return True


def _lock_path(path: Path) -> Path:
    """The file whose lock a store's writer holds for the whole sweep."""
    return path.with_name(path.name + ".lock")


def _require_file_name(out: Path, what: str) -> None:
    if out.is_dir():
        raise IsADirectoryError(f"--out {out} is a directory; name the {what}.")


def _check_replaceable(path: Path) -> None:
    """Refuse to replace ``path`` unless it is a results store that no sweep is writing.

    It is read as an immutable file, so the check leaves no ``-shm`` beside it.
    """
    lock_path = _lock_path(path)
    if lock_path.exists():
        with lock_path.open("r") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise StoreLockedError(
                    f"{path} is being written by a sweep; a copy cannot replace it. "
                    f"Name another --out file."
                ) from None
    _check_header(path)
    connection = sqlite3.connect(f"file:{path.resolve()}?mode=ro&immutable=1", uri=True)
    try:
        is_store = _validate(connection, path)
    finally:
        connection.close()
    if not is_store:
        raise _corrupted_error(path, "it is an empty database")


@contextlib.contextmanager
def _replacing(out: Path) -> Iterator[str]:
    """Yield a temporary file beside ``out`` that replaces it atomically on success."""
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", dir=out.parent)
    os.close(fd)
    try:
        yield tmp
        os.replace(tmp, out)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _decode(row: dict[str, Any]) -> dict[str, Any]:
    return {k: json.loads(v) if k in JSON_COLUMNS and v is not None else v for k, v in row.items()}


class ResultsStore:
    """A results store opened for reading, or for writing by this process alone.

    Use :meth:`open` (a context manager) rather than the constructor.

    Args:
        path: The SQLite file; created (with its folder) when writing a new store.
        write: Open for writing: take the store's writer lock, create the
            tables, switch to WAL mode.

    Raises:
        StoreCorruptedError: The file is not a store or is damaged.
        StoreLockedError: Another process writes it (or, reading, it does not exist).

    """

    def __init__(self, path: str | Path, *, write: bool) -> None:
        self.path = Path(path)
        self._lock_file: IO[str] | None = None
        self._connection: sqlite3.Connection | None = None
        if not write and not self.path.is_file():
            raise StoreError(f"No results store at {self.path}.")
        if self.path.exists():
            _check_header(self.path)
        try:
            if write:
                self._open_for_writing()
            else:
                self._open_for_reading()
        except BaseException:
            self.close()
            raise

    @classmethod
    @contextlib.contextmanager
    def open(cls, path: str | Path, *, write: bool = False) -> Iterator[ResultsStore]:
        """Open the store at ``path`` and close it on exit (see the class arguments)."""
        store = cls(path, write=write)
        try:
            yield store
        finally:
            store.close()

    def _take_writer_lock(self) -> None:
        # SQLite's own locks last one transaction; this one lasts the whole
        # sweep, so two drivers never run the same jobs into one store. The
        # kernel drops it when the process dies, even by SIGKILL.
        self._lock_file = _lock_path(self.path).open("a+")
        try:
            fcntl.flock(self._lock_file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock_file.seek(0)
            holder = self._lock_file.read().strip() or "unknown"
            raise StoreLockedError(
                f"{self.path} is being written by another sweep (process {holder}); "
                f"wait for it to finish or pass another --store path."
            ) from None
        self._lock_file.seek(0)
        self._lock_file.truncate()
        self._lock_file.write(str(os.getpid()))
        self._lock_file.flush()

    def _open_for_writing(self) -> None:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(
                f"Cannot create the folder {self.path.parent} of the results store "
                f"{self.path}: {exc.strerror} ({exc.filename})."
            ) from exc
        self._take_writer_lock()
        # isolation_level=None: transactions are the explicit BEGIN/COMMIT below.
        connection = sqlite3.connect(self.path, timeout=OPEN_TIMEOUT, isolation_level=None)
        self._connection = connection
        is_store = _validate(connection, self.path)
        try:
            # Fails at once if another connection holds a write transaction.
            connection.execute("BEGIN IMMEDIATE")
            connection.execute("COMMIT")
            if not is_store:
                self._create_tables()
            connection.execute("PRAGMA journal_mode=WAL")
        except sqlite3.OperationalError as exc:
            if _is_locked(exc):
                raise _locked_error(self.path, exc) from exc
            raise
        connection.execute(f"PRAGMA busy_timeout={int(WRITE_TIMEOUT * 1000)}")

    def _create_tables(self) -> None:
        from harness import __version__

        assert self._connection is not None
        columns = ", ".join(
            f"{name} {kind} PRIMARY KEY" if name == "job_key" else f"{name} {kind}"
            for name, kind in COLUMNS
        )
        with self._transaction() as c:
            c.execute(f"CREATE TABLE {_MARKER_TABLE} (key TEXT PRIMARY KEY, value TEXT)")
            c.executemany(
                f"INSERT INTO {_MARKER_TABLE} VALUES (?, ?)",
                [("format_version", str(FORMAT_VERSION)), ("created_by", f"harness {__version__}")],
            )
            c.execute(f"CREATE TABLE results ({columns})")

    def _open_for_reading(self) -> None:
        # mode=ro: reading can never change the file, even one of another program.
        uri = f"file:{self.path.resolve()}?mode=ro"
        self._connection = sqlite3.connect(uri, uri=True, timeout=OPEN_TIMEOUT)
        if not _validate(self._connection, self.path):
            raise _corrupted_error(self.path, "it is an empty database")

    @contextlib.contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        assert self._connection is not None
        self._connection.execute("BEGIN IMMEDIATE")
        try:
            yield self._connection
        except BaseException:
            self._connection.execute("ROLLBACK")
            raise
        self._connection.execute("COMMIT")

    def close(self) -> None:
        """Close the database and release the writer lock."""
        if self._connection is not None:
            self._connection.close()
            self._connection = None
        if self._lock_file is not None:
            self._lock_file.close()
            self._lock_file = None

    def statuses(self) -> dict[str, str]:
        """Return the status (``'ok'`` or ``'failed'``) of every stored job, by job key."""
        assert self._connection is not None
        return dict(self._connection.execute("SELECT job_key, status FROM results"))

    def write(self, row: dict[str, Any]) -> bool:
        """Store one finished job's row in its own transaction.

        A failed row is replaced by a new row of the same job (``--retry-failed``);
        a successful row is never replaced.

        Returns:
            Whether the row was written (``False``: the job already succeeded).

        Raises:
            StoreLockedError: Another process kept the store locked too long.

        """
        missing = set(COLUMN_NAMES) - set(row)
        if missing:
            raise ValueError(f"Row of job {row.get('job_key')} lacks columns {sorted(missing)}.")
        placeholders = ", ".join("?" for _ in COLUMN_NAMES)
        values = [row[name] for name in COLUMN_NAMES]
        try:
            with self._transaction() as c:
                old = c.execute(
                    "SELECT status FROM results WHERE job_key = ?", (row["job_key"],)
                ).fetchone()
                if old is not None and old[0] == "ok":
                    return False
                c.execute(f"INSERT OR REPLACE INTO results VALUES ({placeholders})", values)
        except sqlite3.OperationalError as exc:
            if _is_locked(exc):
                raise _locked_error(self.path, exc) from exc
            raise
        return True

    def settings(self, suite: str) -> list[dict[str, Any]]:
        """Return, per stored job of ``suite``, the columns that fix what its label ran.

        Each dict holds ``job_key``, ``env``, ``label``, ``learner``,
        ``learner_options`` (decoded), ``eval_episodes`` and ``env_step_budget``.
        """
        assert self._connection is not None
        cursor = self._connection.execute(
            "SELECT job_key, env, label, learner, learner_options, eval_episodes, "
            "env_step_budget FROM results WHERE suite = ? ORDER BY job_key",
            (suite,),
        )
        names = [d[0] for d in cursor.description]
        return [_decode(dict(zip(names, values, strict=True))) for values in cursor]

    def delete(self, job_keys: list[str]) -> int:
        """Delete the rows of ``job_keys`` in one transaction; return how many there were."""
        try:
            with self._transaction() as c:
                before = c.total_changes
                c.executemany("DELETE FROM results WHERE job_key = ?", [(k,) for k in job_keys])
                return c.total_changes - before
        except sqlite3.OperationalError as exc:
            if _is_locked(exc):
                raise _locked_error(self.path, exc) from exc
            raise

    def rows(self, *, decode: bool = False) -> list[dict[str, Any]]:
        """Return every row, ordered by suite, env, label, corruption, counts, seed.

        Args:
            decode: Parse the JSON columns into Python values.

        """
        assert self._connection is not None
        cursor = self._connection.execute(
            "SELECT * FROM results ORDER BY suite, env, label, corruption, n_corrupted, "
            "n_clean, seed, job_key"
        )
        names = [d[0] for d in cursor.description]
        rows = [dict(zip(names, values, strict=True)) for values in cursor]
        return [_decode(r) for r in rows] if decode else rows

    def export_csv(self, out: str | Path) -> int:
        """Write every row to the CSV file ``out`` (atomically); return the number of rows.

        The canonical CSV of :func:`harness.sweep.row.rows_csv`: JSON columns stay
        JSON text, missing values are empty cells, rows are sorted by ``job_key``.
        """
        out = Path(out)
        _require_file_name(out, "CSV file")
        rows = self.rows()
        with _replacing(out) as tmp, open(tmp, "w", newline="") as f:
            f.write(rows_csv(rows))
        return len(rows)

    def copy_to(self, out: str | Path) -> int:
        """Copy the store to ``out`` (atomically), consistent even while a sweep writes it.

        SQLite's online backup copies one committed state; the copy is in
        rollback-journal mode, so it reads on a medium where no ``-wal`` or
        ``-shm`` file can be made (a read-only checkout). An existing ``out``
        is replaced only when it is a results store itself that no sweep is
        writing (a snapshot refreshed). Returns the number of rows copied.

        Raises:
            StoreError: ``out`` is this store, a store a sweep is writing, or
                an existing file that is not a store (left untouched).

        """
        assert self._connection is not None
        out = Path(out)
        _require_file_name(out, "copy's file")
        if out.exists():
            if out.resolve() == self.path.resolve():
                raise StoreError(f"--out {out} is the store being copied; name another file.")
            _check_replaceable(out)
        with _replacing(out) as tmp:
            copy = sqlite3.connect(tmp, isolation_level=None)
            try:
                self._connection.backup(copy)
                copy.execute("PRAGMA journal_mode=DELETE")
                count = copy.execute("SELECT count(*) FROM results").fetchone()[0]
            finally:
                copy.close()
        # The replaced store's own WAL files: SQLite would replay them into the copy.
        for suffix in ("-wal", "-shm"):
            with contextlib.suppress(FileNotFoundError):
                out.with_name(out.name + suffix).unlink()
        return int(count)


def read_rows(path: str | Path, *, decode: bool = True) -> list[dict[str, Any]]:
    """Return every row of the store at ``path``, read-only (see :meth:`ResultsStore.rows`)."""
    with ResultsStore.open(path) as store:
        return store.rows(decode=decode)
