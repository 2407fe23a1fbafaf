"""Result rows as a leaderboard reads them: from a results store or from its CSV export.

A row is one sweep job's outcome with the columns of the results store (table
``results``; ``harness results export`` writes the same columns to CSV). This
module reads rows from either source into :class:`Run` records with typed,
parsed fields, and writes the raw rows back as a canonical CSV (columns in
store order, rows sorted by ``job_key``) so a leaderboard directory carries
the exact rows it was made from.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.names import NAME_HINT, is_safe_name
from harness.sweep.jobs import is_control
from harness.sweep.row import COLUMN_NAMES, DOCUMENTED_COLUMNS, JSON_COLUMNS
from harness.sweep.row import COLUMNS as STORE_COLUMNS

# The store's schema is the one source of the column names and their types.
#: The columns every rows file has, in store order.
COLUMNS = DOCUMENTED_COLUMNS
#: Columns the sweep runner adds beyond the documented ones; read when present.
OPTIONAL_COLUMNS = COLUMN_NAMES[len(DOCUMENTED_COLUMNS) :]
_INT = frozenset(name for name, kind in STORE_COLUMNS if kind == "INTEGER")
_FLOAT = frozenset(name for name, kind in STORE_COLUMNS if kind == "REAL")
_JSON = JSON_COLUMNS
#: Columns a leaderboard cannot do without.
REQUIRED = ("job_key", "suite", "env", "learner", "corruption", "n_clean", "n_corrupted", "seed")
#: Columns a rows file must have, though a failed job's cells in them are empty.
REQUIRED_HEADER = (*REQUIRED, "status", "mean_return", "normalized_return")
#: Columns whose values name files of a leaderboard directory (boards/ENV--CORRUPTION.md).
NAME_COLUMNS = ("suite", "env", "learner", "label", "corruption")


class RowError(ValueError):
    """A result row that cannot be read; the message names the source, row and column."""


@dataclass(frozen=True)
class Run:
    """One job's outcome, parsed.

    Attributes:
        job_key: The job's unique key.
        suite: Name of the suite the job belongs to.
        env: Environment name.
        learner: Learner registry name.
        label: Name of the learner configuration (the suite's learner table),
            the learner name when the row has no ``label`` column.
        learner_options: Learner options, as given to the learner.
        corruption: Corruption name.
        corruption_options: Corruption options.
        n_clean: Clean demonstrations.
        n_corrupted: Corrupted demonstrations.
        share: ``n_corrupted / (n_clean + n_corrupted)``.
        seed: The job's seed.
        ok: Whether the job succeeded (status ``'ok'``).
        mean_return: Mean evaluation return (``nan`` for failed jobs).
        normalized_return: ``(R - R_random) / (R_expert - R_random)``, ``nan``
            when unknown.
        fit_seconds: Wall time of the fit.
        env_steps: Environment steps the learner used.
        weighted: Whether the learner reported demonstration weights.
        precision: Detection precision (``nan`` if undefined or unweighted).
        recall: Detection recall.
        auroc: Detection AUROC.
        versions: Package versions recorded with the row.
        harness_version: Version of the harness that ran the job.
        learner_distribution: Distribution providing the learner.
        learner_version: That distribution's version.
        episodes: Evaluation episodes behind ``mean_return``.
        env_step_budget: Environment steps an interactive learner was allowed,
            ``None`` when the row does not record it.
        cpu_seconds: CPU time of the whole job (demonstrations, fit,
            evaluation) in its worker process, ``nan`` when not recorded.
            Unlike wall time, it does not grow when other processes share the cores.

    """

    job_key: str
    suite: str
    env: str
    learner: str
    label: str
    learner_options: Mapping[str, Any]
    corruption: str
    corruption_options: Mapping[str, Any]
    n_clean: int
    n_corrupted: int
    share: float
    seed: int
    ok: bool
    mean_return: float
    normalized_return: float
    fit_seconds: float
    env_steps: int
    weighted: bool
    precision: float
    recall: float
    auroc: float
    versions: Mapping[str, str]
    harness_version: str
    learner_distribution: str
    learner_version: str
    episodes: int
    env_step_budget: int | None
    cpu_seconds: float

    @property
    def is_control(self) -> bool:
        """Whether the row is an information-free control (random rollouts, no clean one)."""
        return is_control(self.corruption, self.n_clean)


def _blank(value: Any) -> bool:
    return value is None or (isinstance(value, str) and value.strip() == "")


def _integer(value: Any) -> int:
    number = float(value) if isinstance(value, str) else value
    if isinstance(number, bool) or not float(number).is_integer():
        raise ValueError("not an integer")
    return int(number)


def _parse(column: str, value: Any, where: str) -> Any:
    if _blank(value):
        return None
    try:
        if column in _INT:
            return _integer(value)
        if column in _FLOAT:
            number = float(value)
            if not math.isfinite(number):
                raise ValueError("not a finite number")
            return number
        if column in _JSON:
            return json.loads(value) if isinstance(value, str) else value
    except (TypeError, ValueError, OverflowError) as exc:
        raise RowError(
            f"{where}: column '{column}' holds {value!r}, which is not valid: {exc}"
        ) from exc
    text = str(value)
    if column in NAME_COLUMNS and not is_safe_name(text):
        raise RowError(
            f"{where}: column '{column}' holds {text!r}, which is not a valid name ({NAME_HINT})."
        )
    return text


def _float(value: float | None) -> float:
    return float("nan") if value is None else float(value)


def parse_row(row: Mapping[str, Any], where: str) -> Run:
    """Turn one raw row (CSV strings or SQLite values) into a :class:`Run`.

    Args:
        row: The row's columns by name.
        where: Where the row comes from, for error messages (``"rows.csv, row 3"``).

    Raises:
        RowError: A required column is missing or a value does not parse.

    """
    missing = [c for c in REQUIRED if c not in row or _blank(row[c])]
    if missing:
        raise RowError(f"{where}: missing required column(s) {', '.join(missing)}.")
    p = {c: _parse(c, row.get(c), where) for c in COLUMNS + OPTIONAL_COLUMNS}
    share = p["share"]
    if share is None:
        total = p["n_clean"] + p["n_corrupted"]
        share = p["n_corrupted"] / total if total else float("nan")
    status = p["status"] or "ok"
    if status not in ("ok", "failed"):
        raise RowError(f"{where}: column 'status' is {status!r}; expected 'ok' or 'failed'.")
    if status == "ok" and p["mean_return"] is None:
        raise RowError(f"{where}: the job succeeded but column 'mean_return' is empty.")
    return Run(
        job_key=p["job_key"],
        suite=p["suite"],
        env=p["env"],
        learner=p["learner"],
        label=label_of(p),
        learner_options=p["learner_options"] or {},
        corruption=p["corruption"],
        corruption_options=p["corruption_options"] or {},
        n_clean=p["n_clean"],
        n_corrupted=p["n_corrupted"],
        share=float(share),
        seed=p["seed"],
        ok=status == "ok",
        mean_return=_float(p["mean_return"]),
        normalized_return=_float(p["normalized_return"]),
        fit_seconds=_float(p["fit_seconds"]),
        env_steps=p["env_steps"] or 0,
        weighted=p["weights"] is not None,
        precision=_float(p["precision"]),
        recall=_float(p["recall"]),
        auroc=_float(p["auroc"]),
        versions=p["versions"] or {},
        harness_version=p["harness_version"] or "",
        learner_distribution=p["learner_distribution"] or "",
        learner_version=p["learner_version"] or "",
        episodes=p["eval_episodes"] or len(p["episode_returns"] or []),
        env_step_budget=p["env_step_budget"],
        cpu_seconds=_float((p["timings"] or {}).get("cpu")),
    )


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """Read the raw rows of a CSV export (header line, one job per line)."""
    path = Path(path)
    with path.open(newline="", encoding="utf-8") as handle:
        reader = csv.DictReader(handle)
        try:
            missing = [c for c in REQUIRED_HEADER if c not in (reader.fieldnames or ())]
            if missing:
                raise RowError(f"{path}: the header lacks required column(s) {', '.join(missing)}.")
            rows = []
            for row in reader:
                if None in row:
                    raise RowError(f"{path}, line {reader.line_num}: more cells than the header.")
                rows.append(dict(row))
        except csv.Error as exc:
            raise RowError(f"{path}, line {reader.line_num}: not valid CSV ({exc}).") from exc
        return rows


def read_store(path: str | Path) -> list[dict[str, Any]]:
    """Read the raw rows of a results store, read-only (JSON columns stay JSON text).

    Raises:
        harness.sweep.store.StoreError: No store at ``path``, or not a valid one.

    """
    from harness.sweep.store import read_rows

    return read_rows(path, decode=False)


def label_of(row: Mapping[str, Any]) -> str:
    """Return a raw row's learner label: its ``label``, else (rows without one) its learner."""
    return str(row.get("label") or row["learner"])


def suites_of(rows: Iterable[Mapping[str, Any]]) -> list[str]:
    """Return the distinct suite names of raw rows, sorted."""
    return sorted({str(row["suite"]) for row in rows})


def parse_rows(rows: Iterable[Mapping[str, Any]], source: str) -> list[Run]:
    """Parse raw rows into runs sorted by ``job_key``; duplicate keys are an error."""
    runs = [parse_row(row, f"{source}, row {i + 1}") for i, row in enumerate(rows)]
    runs.sort(key=lambda r: r.job_key)
    for first, second in zip(runs, runs[1:], strict=False):
        if first.job_key == second.job_key:
            raise RowError(f"{source}: job_key {first.job_key!r} appears twice.")
    return runs
