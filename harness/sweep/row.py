"""The result row of one job: its columns, and the rows of jobs that failed.

A row is a flat dict with one entry per column of :data:`COLUMNS`; the columns
in :data:`JSON_COLUMNS` hold JSON text, so a row goes into SQLite and into a
CSV file unchanged. The first columns are the project's shared row format;
``label``, ``eval_episodes``, ``env_step_budget`` and ``timings`` (wall seconds
spent making demonstrations, corrupting, fitting, evaluating, and the whole
job, and the job's CPU seconds) follow it.
"""

from __future__ import annotations

import csv
import datetime
import functools
import importlib.metadata as metadata
import io
import json
import math
import platform
from collections.abc import Iterable, Mapping
from typing import Any

from harness.sweep.jobs import Job

#: Every column of a row, in order, with its SQLite type.
COLUMNS: tuple[tuple[str, str], ...] = (
    ("job_key", "TEXT"),
    ("suite", "TEXT"),
    ("env", "TEXT"),
    ("learner", "TEXT"),
    ("learner_options", "TEXT"),
    ("corruption", "TEXT"),
    ("corruption_options", "TEXT"),
    ("n_clean", "INTEGER"),
    ("n_corrupted", "INTEGER"),
    ("share", "REAL"),
    ("seed", "INTEGER"),
    ("status", "TEXT"),
    ("mean_return", "REAL"),
    ("normalized_return", "REAL"),
    ("episode_returns", "TEXT"),
    ("fit_seconds", "REAL"),
    ("env_steps", "INTEGER"),
    ("weights", "TEXT"),
    ("corrupted_labels", "TEXT"),
    ("precision", "REAL"),
    ("recall", "REAL"),
    ("auroc", "REAL"),
    ("diagnostics", "TEXT"),
    ("harness_version", "TEXT"),
    ("learner_distribution", "TEXT"),
    ("learner_version", "TEXT"),
    ("versions", "TEXT"),
    ("started_at", "TEXT"),
    ("finished_at", "TEXT"),
    ("traceback", "TEXT"),
    ("label", "TEXT"),
    ("eval_episodes", "INTEGER"),
    ("env_step_budget", "INTEGER"),
    ("timings", "TEXT"),
)
COLUMN_NAMES: tuple[str, ...] = tuple(name for name, _ in COLUMNS)
#: The shared row format's columns (the first ones); a rows file must have them all.
DOCUMENTED_COLUMNS: tuple[str, ...] = COLUMN_NAMES[: COLUMN_NAMES.index("traceback") + 1]
#: Columns holding JSON text.
JSON_COLUMNS = frozenset(
    {
        "learner_options",
        "corruption_options",
        "episode_returns",
        "weights",
        "corrupted_labels",
        "diagnostics",
        "versions",
        "timings",
    }
)
#: Columns that differ between two runs of the same job (clock readings).
TIMING_COLUMNS = frozenset({"fit_seconds", "started_at", "finished_at", "timings"})
#: Distributions whose versions every row records (besides the harness and the plugins).
RECORDED_DISTRIBUTIONS = (
    "numpy",
    "scipy",
    "torch",
    "gymnasium",
    "imitation",
    "stable-baselines3",
    "sb3-contrib",
)


def now() -> str:
    """Return the current UTC time as ISO 8601 with milliseconds."""
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="milliseconds")


def to_json(value: Any) -> str:
    """Serialize ``value`` as compact JSON; NaN and infinities become ``null``."""
    return json.dumps(_finite(value), separators=(",", ":"), sort_keys=True)


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return _finite(value.tolist())
    return value


def _version(distribution: str) -> str | None:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


@functools.cache
def base_versions() -> dict[str, str | None]:
    """Return the Python version and the versions of :data:`RECORDED_DISTRIBUTIONS`."""
    versions: dict[str, str | None] = {"python": platform.python_version()}
    versions.update({name: _version(name) for name in RECORDED_DISTRIBUTIONS})
    return versions


def plugin_versions(job: Job) -> dict[str, Any]:
    """Return the harness version and the distributions of the job's plugins.

    Returns:
        ``harness_version``, ``learner_distribution``, ``learner_version`` and
        ``versions`` (JSON: :func:`base_versions` plus one entry per plugin
        distribution). A plugin that is not registered is left out.

    """
    from harness import __version__, plugins
    from harness.registry import RegistryError

    versions: dict[str, Any] = dict(base_versions())
    versions["harness"] = __version__
    learner_dist = learner_version = None
    lookups = [("learner", plugins.learners, job.learner), ("env", plugins.envs, job.env)]
    if job.n_corrupted:
        lookups.append(("corruption", plugins.corruptions, job.corruption))
    for kind, registry, name in lookups:
        try:
            info = registry.info(name)
        except RegistryError:
            continue
        versions[info.distribution] = info.version
        if kind == "learner":
            learner_dist, learner_version = info.distribution, info.version
    return {
        "harness_version": __version__,
        "learner_distribution": learner_dist,
        "learner_version": learner_version,
        "versions": to_json(versions),
    }


def spec_columns(job: Job) -> dict[str, Any]:
    """Return the columns that describe the job itself."""
    return {
        "job_key": job.key,
        "suite": job.suite,
        "env": job.env,
        "learner": job.learner,
        "learner_options": to_json(job.learner_options),
        "corruption": job.corruption,
        "corruption_options": to_json(job.corruption_options),
        "n_clean": job.n_clean,
        "n_corrupted": job.n_corrupted,
        "share": job.share,
        "seed": job.seed,
        "label": job.label,
        "eval_episodes": job.eval_episodes,
        "env_step_budget": job.env_step_budget,
    }


def failed_row(
    job: Job,
    traceback: str,
    *,
    started_at: str,
    finished_at: str | None = None,
    timings: dict[str, float] | None = None,
) -> dict[str, Any]:
    """Return the row of a job that failed.

    Args:
        job: The job.
        traceback: The formatted traceback, or a message saying why the job
            failed (timeout, a dead worker).
        started_at: When it started.
        finished_at: When it was given up; now by default.
        timings: The stages it finished, in seconds.

    """
    row = dict.fromkeys(COLUMN_NAMES)
    row.update(spec_columns(job))
    row.update(plugin_versions(job))
    row.update(
        status="failed",
        traceback=traceback,
        started_at=started_at,
        finished_at=finished_at or now(),
        timings=to_json(timings or {}),
    )
    return row


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    if isinstance(value, (dict, list)):
        return json.dumps(value, sort_keys=True)
    return str(value)


def rows_csv(rows: Iterable[Mapping[str, Any]]) -> str:
    """Return raw rows as canonical CSV text, sorted by ``job_key``: the one CSV writer.

    Both ``harness results export`` and a leaderboard's ``rows.csv`` are
    written by it, and :mod:`harness.leaderboard.rows` reads either back.

    The documented columns come first in store order, then any other column
    the rows have (e.g. ``label``), alphabetically.
    """
    ordered = sorted(rows, key=lambda r: str(r["job_key"]))
    extra = sorted({c for row in ordered for c in row} - set(DOCUMENTED_COLUMNS))
    columns = DOCUMENTED_COLUMNS + tuple(extra)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in ordered:
        writer.writerow([_cell(row.get(c)) for c in columns])
    return buffer.getvalue()
