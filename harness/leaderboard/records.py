"""Leaderboard data for programs: the CSV files and the JSON document.

Pure functions of a :class:`~harness.leaderboard.boards.Leaderboard`: the
same numbers always give the same text. Every aggregated number keeps six
decimals, with an empty field (CSV) or ``null`` (JSON) where it is undefined;
the Markdown tables for people are :mod:`harness.leaderboard.tables`.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Sequence
from typing import Any

from harness.leaderboard.aggregate import options_text
from harness.leaderboard.boards import Control, Leaderboard
from harness.leaderboard.stats import NAN_INTERVAL, SHARE_RANGE, Interval
from harness.leaderboard.tables import NORMALIZATION

#: Decimals kept in CSV and JSON.
DIGITS = 6


def number(value: float | int | None) -> float | int | None:
    """Round a number for CSV/JSON; ``None`` for undefined values."""
    if value is None:
        return None
    if isinstance(value, int):
        return value
    if math.isnan(value):
        return None
    return round(float(value), DIGITS)


def _csv(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow(["" if v is None else v for v in (number_or_text(v) for v in row)])
    return buffer.getvalue()


def number_or_text(value: Any) -> Any:
    """Round floats as :func:`number` does; leave other values alone."""
    return number(value) if isinstance(value, float) else value


def _interval(key: str, interval: Interval, prefix: str = "") -> dict[str, float | None]:
    """Return ``interval`` as rounded fields: ``key``, ``PREFIXci_low`` and ``PREFIXci_high``."""
    return {
        key: number(interval.value),
        f"{prefix}ci_low": number(interval.low),
        f"{prefix}ci_high": number(interval.high),
    }


def cells_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per board, learner and level: IQM normalized return, raw return."""
    records = []
    for board in leaderboard.boards:
        for label in board.learners:
            for level in board.levels:
                cell = board.cells.get((label, level))
                if cell is None:
                    continue
                records.append(
                    {
                        "env": board.env,
                        "corruption": board.corruption,
                        "n_clean": level.n_clean,
                        "n_corrupted": level.n_corrupted,
                        "share": number(level.share),
                        "learner": label,
                        "n": cell.n,
                        "failed": cell.failed,
                        **_interval("iqm", cell.normalized),
                        "mean_return": number(cell.mean_return),
                        "seeds": list(cell.seeds),
                    }
                )
    return records


def scores_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per board and learner: rank, robustness score and its interval."""
    return [
        {
            "env": board.env,
            "corruption": board.corruption,
            "n_clean": board.n_clean,
            "rank": rank,
            "learner": label,
            **_interval("robustness", board.scores[label]),
        }
        for board in leaderboard.boards
        for rank, label in enumerate(board.learners, start=1)
    ]


def detection_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per board, weighting learner and level."""
    return [
        {
            "env": board.env,
            "corruption": board.corruption,
            "n_clean": d.level.n_clean,
            "n_corrupted": d.level.n_corrupted,
            "share": number(d.level.share),
            "learner": d.learner,
            "n": d.n,
            "precision": number(d.precision),
            "recall": number(d.recall),
            "auroc": number(d.auroc),
        }
        for board in leaderboard.boards
        for d in board.detection
    ]


def improvement_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per board and (reference learner, baseline) pair."""
    return [
        {
            "env": board.env,
            "corruption": board.corruption,
            "n_clean": board.n_clean,
            "learner": imp.learner,
            "baseline": imp.baseline,
            **_interval("probability", imp.probability),
            "levels": imp.levels,
        }
        for board in leaderboard.boards
        for imp in board.improvements
    ]


def cost_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per environment and learner."""
    return [
        {
            "env": c.env,
            "learner": c.learner,
            "runs": c.runs,
            "fit_seconds_mean": number(c.fit_seconds_mean),
            "fit_seconds_max": number(c.fit_seconds_max),
            "cpu_seconds_mean": number(c.cpu_seconds_mean),
            "env_steps_mean": number(c.env_steps_mean),
            "env_steps_max": c.env_steps_max,
            "env_step_budget": c.env_step_budget,
        }
        for c in leaderboard.costs
    ]


def control_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per environment and learner: its control's IQM normalized return."""
    return [_control_record(c) for c in leaderboard.controls]


def _control_record(control: Control) -> dict[str, Any]:
    cell = control.cell
    return {
        "env": control.env,
        "learner": cell.learner,
        "n_clean": cell.level.n_clean,
        "n_corrupted": cell.level.n_corrupted,
        "n": cell.n,
        "failed": cell.failed,
        **_interval("iqm", cell.normalized),
        "mean_return": number(cell.mean_return),
        "seeds": list(cell.seeds),
    }


def value_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return the value from demonstrations per board and learner, then per level.

    ``measure`` is ``"robustness"`` for the robustness score minus the control
    IQM (its ``n_corrupted`` and ``share`` are empty) and ``"cell"`` for a
    cell's IQM minus the control IQM.
    """
    records = []
    for board in leaderboard.boards:
        for label in board.learners:
            if label not in board.controls:
                continue
            entries = [(None, board.value_scores.get(label, NAN_INTERVAL))] + [
                (level, board.values[(label, level)])
                for level in board.levels
                if (label, level) in board.values
            ]
            for level, value in entries:
                records.append(
                    {
                        "env": board.env,
                        "corruption": board.corruption,
                        "n_clean": board.n_clean,
                        "n_corrupted": None if level is None else level.n_corrupted,
                        "share": None if level is None else number(level.share),
                        "learner": label,
                        "measure": "robustness" if level is None else "cell",
                        **_interval("value", value),
                    }
                )
    return records


def across_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per group and learner: the mean robustness score and its interval."""
    return [
        {
            "corruption": a.corruption,
            "n_clean": a.n_clean,
            "learner": a.learner,
            "boards": a.boards,
            "envs": list(a.envs),
            **_interval("robustness", a.score),
            **_interval("value", a.value, "value_"),
        }
        for a in leaderboard.across
    ]


def records_csv(records: Sequence[dict[str, Any]], header: Sequence[str]) -> str:
    """Return records as CSV with the given columns; lists become JSON text."""
    rows = [[json.dumps(r[k]) if isinstance(r[k], list) else r[k] for k in header] for r in records]
    return _csv(header, rows)


#: The CSV files of a leaderboard: file name -> (records function, columns).
CSV_FILES = {
    "cells.csv": (
        cells_records,
        (
            "env",
            "corruption",
            "n_clean",
            "n_corrupted",
            "share",
            "learner",
            "n",
            "failed",
            "iqm",
            "ci_low",
            "ci_high",
            "mean_return",
            "seeds",
        ),
    ),
    "scores.csv": (
        scores_records,
        ("env", "corruption", "n_clean", "rank", "learner", "robustness", "ci_low", "ci_high"),
    ),
    "detection.csv": (
        detection_records,
        (
            "env",
            "corruption",
            "n_clean",
            "n_corrupted",
            "share",
            "learner",
            "n",
            "precision",
            "recall",
            "auroc",
        ),
    ),
    "improvement.csv": (
        improvement_records,
        (
            "env",
            "corruption",
            "n_clean",
            "learner",
            "baseline",
            "probability",
            "ci_low",
            "ci_high",
            "levels",
        ),
    ),
    "cost.csv": (
        cost_records,
        (
            "env",
            "learner",
            "runs",
            "fit_seconds_mean",
            "fit_seconds_max",
            "cpu_seconds_mean",
            "env_steps_mean",
            "env_steps_max",
            "env_step_budget",
        ),
    ),
}


#: The CSV files of a leaderboard whose rows have controls (absent otherwise).
CONTROL_CSV_FILES = {
    "controls.csv": (
        control_records,
        (
            "env",
            "learner",
            "n_clean",
            "n_corrupted",
            "n",
            "failed",
            "iqm",
            "ci_low",
            "ci_high",
            "mean_return",
            "seeds",
        ),
    ),
    "value.csv": (
        value_records,
        (
            "env",
            "corruption",
            "n_clean",
            "n_corrupted",
            "share",
            "learner",
            "measure",
            "value",
            "ci_low",
            "ci_high",
        ),
    ),
}


#: The CSV file of a leaderboard with scores across environments (absent otherwise).
ACROSS_CSV_FILES = {
    "across.csv": (
        across_records,
        (
            "corruption",
            "n_clean",
            "learner",
            "boards",
            "envs",
            "robustness",
            "ci_low",
            "ci_high",
            "value",
            "value_ci_low",
            "value_ci_high",
        ),
    ),
}


def csv_files(leaderboard: Leaderboard) -> dict[str, tuple[Any, tuple[str, ...]]]:
    """Return the CSV files this leaderboard has: :data:`CSV_FILES`, then the optional ones."""
    return {
        **CSV_FILES,
        **(ACROSS_CSV_FILES if leaderboard.across else {}),
        **(CONTROL_CSV_FILES if leaderboard.controls else {}),
    }


def leaderboard_json(leaderboard: Leaderboard) -> str:
    """Return every aggregated number and the provenance facts as one JSON document."""
    document = {
        "suite": leaderboard.suite,
        "runs": leaderboard.runs,
        "failed": leaderboard.failed,
        "seeds": list(leaderboard.seeds),
        "eval_episodes": list(leaderboard.eval_episodes),
        "normalization": NORMALIZATION,
        "robustness_range": list(SHARE_RANGE),
        "references": [
            {"env": r.env, "random": number(r.random), "expert": number(r.expert)}
            for r in leaderboard.references
        ],
        "learners": [
            {
                "label": info.label,
                "learner": info.learner,
                "options": json.loads(options_text(info.options)),
                "distribution": info.distribution,
                "versions": list(info.versions),
            }
            for info in leaderboard.learners
        ],
        "versions": {k: list(v) for k, v in leaderboard.versions.items()},
        "harness_versions": list(leaderboard.harness_versions),
        "boards": [
            {
                "env": board.env,
                "corruption": board.corruption,
                "corruption_options": json.loads(options_text(board.corruption_options)),
                "n_clean": board.n_clean,
                "levels": [
                    {
                        "n_clean": v.n_clean,
                        "n_corrupted": v.n_corrupted,
                        "share": number(v.share),
                    }
                    for v in board.levels
                ],
                "ranking": list(board.learners),
            }
            for board in leaderboard.boards
        ],
        **{
            name[: -len(".csv")]: records(leaderboard)
            for name, (records, _) in csv_files(leaderboard).items()
        },
    }
    return json.dumps(document, indent=2, sort_keys=True, allow_nan=False) + "\n"
