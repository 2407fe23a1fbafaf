"""Driving a sweep: resume from the store, feed an executor, record rows, show progress.

:func:`run_sweep` is the whole sweep: it lists the spec's jobs, skips those
already in the store, keeps the executor's workers busy, writes each finished
job's row in its own transaction, and shows a ``rich`` progress bar (done,
failed, running, ETA). Ctrl-C stops it cleanly: running jobs are abandoned,
every finished row stays, and running the same sweep again resumes.
"""

from __future__ import annotations

import json
import signal
import threading
import time
from collections import Counter, deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.markup import escape
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Table

from harness.sweep.executors import Executor, make_executor
from harness.sweep.jobs import Job
from harness.sweep.spec import SweepSpec
from harness.sweep.store import ResultsStore

#: Seconds between progress refreshes while no job finishes.
POLL_SECONDS = 0.2
#: Failed jobs listed in the summary; the rest are counted.
LISTED_FAILURES = 20


@dataclass(frozen=True)
class Failure:
    """A job that failed in this run.

    Attributes:
        job: The job.
        error: The last line of its traceback.

    """

    job: Job
    error: str


@dataclass(frozen=True)
class Summary:
    """What a sweep did.

    Attributes:
        suite: The suite's name.
        store: The store's path.
        total: Jobs in the sweep.
        skipped: Jobs already in the store, not run again.
        ok: Jobs that succeeded in this run.
        failed: Jobs that failed in this run.
        abandoned: Jobs queued or running when the sweep was interrupted.
        interrupted: Whether Ctrl-C stopped the sweep.
        seconds: Wall time of this run.
        failures: The failed jobs of this run.
        by_label: For each learner label, the count of its jobs in the store
            by status (``ok``, ``failed``) and ``missing`` (not in the store).

    """

    suite: str
    store: Path
    total: int
    skipped: int
    ok: int
    failed: int
    abandoned: int
    interrupted: bool
    seconds: float
    failures: tuple[Failure, ...] = ()
    by_label: dict[str, dict[str, int]] = field(default_factory=dict)

    @property
    def exit_code(self) -> int:
        """130 when interrupted, 1 when a job failed, 0 otherwise."""
        if self.interrupted:
            return 130
        return 1 if self.failed else 0


def _last_line(text: str | None) -> str:
    lines = [line for line in (text or "").splitlines() if line.strip()]
    return lines[-1].strip() if lines else "(no traceback)"


def _progress(console: Console, enabled: bool) -> Progress:
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn(
            "[green]{task.fields[ok]} ok[/] [red]{task.fields[failed]} failed[/] "
            "[cyan]{task.fields[running]} running[/]"
        ),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=console,
        disable=not enabled,
    )


class _Interrupts:
    """Turns the first Ctrl-C or SIGTERM into a flag the sweep loop checks between rows.

    So a row the executor handed back is always written, never lost half-way,
    and the executor shuts its workers down; a second signal raises
    ``KeyboardInterrupt`` at once. SIGTERM is what ``kill PID`` and cluster
    schedulers send before they kill. Outside the main thread (where handlers
    cannot be installed) both act as usual.
    """

    def __init__(self) -> None:
        self.requested = False
        self._previous: dict[int, Any] = {}

    def _handle(self, signum: int, frame: Any) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __enter__(self) -> _Interrupts:
        if threading.current_thread() is not threading.main_thread():
            return self
        # A process started with Ctrl-C ignored (nohup, a background job) keeps ignoring it.
        for sig in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(sig) is not signal.SIG_IGN:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, previous in self._previous.items():
            signal.signal(sig, previous)


def pending_jobs(jobs: Sequence[Job], statuses: dict[str, str], *, retry_failed: bool) -> list[Job]:
    """Return the jobs still to run: not in the store, or failed when ``retry_failed``."""
    return [
        job
        for job in jobs
        if job.key not in statuses or (retry_failed and statuses[job.key] == "failed")
    ]


class ChangedSettingsError(ValueError):
    """The store holds rows of a label run with other settings than the sweep gives it now."""


#: What fixes a label's numbers besides the grid cell: rows that differ in one of these
#: must never be pooled under the label.
LABEL_SETTINGS = ("learner", "learner_options", "eval_episodes", "env_step_budget")


def _settings_text(settings: dict[str, Any]) -> str:
    return json.dumps(settings, sort_keys=True, separators=(",", ":"))


def changed_rows(
    jobs: Sequence[Job], stored: Sequence[dict[str, Any]]
) -> dict[tuple[str, str], tuple[list[str], dict[str, tuple[set[str], str]]]]:
    """Find stored rows whose label now runs with other settings.

    Args:
        jobs: The sweep's jobs (all of one suite).
        stored: :meth:`ResultsStore.settings` of that suite.

    Returns:
        By ``(env, label)``: the stale rows' job keys, and per differing setting
        the stored values and the new value (JSON text).

    """
    now: dict[tuple[str, str], dict[str, Any]] = {}
    for job in jobs:
        now.setdefault(
            (job.env, job.label),
            {
                "learner": job.learner,
                "learner_options": json.loads(json.dumps(dict(job.learner_options))),
                "eval_episodes": job.eval_episodes,
                "env_step_budget": job.env_step_budget,
            },
        )
    changes: dict[tuple[str, str], tuple[list[str], dict[str, tuple[set[str], str]]]] = {}
    for row in stored:
        new = now.get((row["env"], row["label"]))
        if new is None:
            continue
        differing = [k for k in LABEL_SETTINGS if row[k] != new[k]]
        if not differing:
            continue
        keys, fields = changes.setdefault((row["env"], row["label"]), ([], {}))
        keys.append(row["job_key"])
        for k in differing:
            old, _ = fields.setdefault(k, (set(), _settings_text(new[k])))
            old.add(_settings_text(row[k]))
    return changes


def _check_settings(
    store: ResultsStore, spec: SweepSpec, jobs: Sequence[Job], replace: bool, console: Console
) -> None:
    changes = changed_rows(jobs, store.settings(spec.name))
    if not changes:
        return
    described = "; ".join(
        f"label '{label}' on {env}: "
        + ", ".join(
            f"{k} {' or '.join(sorted(old))} stored, {new} now" for k, (old, new) in fields.items()
        )
        for (env, label), (_, fields) in sorted(changes.items())
    )
    stale = [key for keys, _ in changes.values() for key in keys]
    if not replace:
        raise ChangedSettingsError(
            f"{store.path} holds {len(stale)} rows of suite '{spec.name}' run with other "
            f"settings than now ({described}); a leaderboard would pool them with the new "
            "rows. Pass --replace-changed to delete those rows and run the jobs anew, or "
            "use another --store."
        )
    store.delete(stale)
    console.print(
        f"Deleted {len(stale)} rows whose settings changed ({described}).",
        highlight=False,
        soft_wrap=True,
    )


def run_sweep(
    spec: SweepSpec,
    store_path: str | Path,
    *,
    executor: str | Executor = "local",
    workers: int | None = None,
    ray_address: str | None = None,
    job_timeout: float | None = None,
    retry_failed: bool = False,
    replace_changed: bool = False,
    console: Console | None = None,
    progress: bool = True,
) -> Summary:
    """Run every job of ``spec`` that the store at ``store_path`` does not hold yet.

    Args:
        spec: The sweep.
        store_path: The SQLite results store; created if missing.
        executor: ``"local"``, ``"ray"``, or an :class:`Executor` (which this
            function shuts down when it returns).
        workers: Worker processes (local) or jobs in flight (Ray); one per core by default.
        ray_address: Address of an existing Ray cluster; a local instance otherwise.
        job_timeout: Seconds a job may run; overrides the suite's ``job_timeout``.
        retry_failed: Run the jobs stored as failed again (their rows are replaced).
        replace_changed: Delete the stored rows of a label whose settings
            (:data:`LABEL_SETTINGS`) differ from the sweep's, and run its jobs anew;
            by default such rows stop the sweep before it starts.
        console: Where progress and messages go; standard output by default.
        progress: Show the progress bar.

    Returns:
        The summary; print it with :func:`print_summary`.

    Raises:
        SpecError: The spec names an unknown plugin or option.
        StoreError: The store is damaged, not a store, or used by another process.
        ChangedSettingsError: The store holds rows of a label run with other
            settings, and ``replace_changed`` is false.

    """
    console = console or Console()
    jobs = spec.jobs()
    by_key = {job.key: job for job in jobs}
    timeout = job_timeout if job_timeout is not None else spec.job_timeout
    start = time.monotonic()
    counts: Counter[str] = Counter()
    failures: list[Failure] = []
    interrupted = False
    with ResultsStore.open(store_path, write=True) as store:
        try:
            _check_settings(store, spec, jobs, replace_changed, console)
        except BaseException:
            if not isinstance(executor, str):
                executor.shutdown()
            raise
        todo = deque(pending_jobs(jobs, store.statuses(), retry_failed=retry_failed))
        skipped = len(jobs) - len(todo)
        if skipped:
            console.print(
                f"{skipped} of {len(jobs)} jobs are already in {store.path}; skipping them.",
                soft_wrap=True,
            )
        in_flight = 0
        if isinstance(executor, str):
            executor = make_executor(
                executor, workers=workers, job_timeout=timeout, ray_address=ray_address
            )
        console.print(
            f"Running {len(todo)} jobs of suite '{spec.name}' into {store.path} on "
            f"{type(executor).__name__} ({executor.slots} at a time"
            + (f", {timeout:g} s timeout per job)." if timeout is not None else ")."),
            highlight=False,
            soft_wrap=True,
        )
        bar = _progress(console, progress)
        try:
            with _Interrupts() as interrupts, executor, bar:
                task = bar.add_task(spec.name, total=len(todo), ok=0, failed=0, running=0)
                while (todo or in_flight) and not interrupts.requested:
                    while todo and in_flight < executor.capacity:
                        executor.submit(todo.popleft())
                        in_flight += 1
                    for row in executor.wait(POLL_SECONDS):
                        store.write(row)
                        in_flight -= 1
                        counts[row["status"]] += 1
                        if row["status"] != "ok":
                            failure = Failure(by_key[row["job_key"]], _last_line(row["traceback"]))
                            failures.append(failure)
                            what = escape(f"{failure.job.describe()}: {failure.error}")
                            bar.console.print(
                                f"[red]failed[/] {what}",
                                highlight=False,
                                soft_wrap=True,
                            )
                        bar.advance(task)
                    bar.update(
                        task, ok=counts["ok"], failed=counts["failed"], running=executor.running
                    )
                interrupted = interrupts.requested
        except KeyboardInterrupt:
            interrupted = True
        statuses = store.statuses()
    by_label: dict[str, Counter[str]] = {}
    for job in jobs:
        by_label.setdefault(job.label, Counter())[statuses.get(job.key, "missing")] += 1
    return Summary(
        suite=spec.name,
        store=Path(store_path),
        total=len(jobs),
        skipped=skipped,
        ok=counts["ok"],
        failed=counts["failed"],
        abandoned=in_flight + len(todo) if interrupted else 0,
        interrupted=interrupted,
        seconds=time.monotonic() - start,
        failures=tuple(failures),
        by_label={label: dict(c) for label, c in by_label.items()},
    )


def print_summary(summary: Summary, console: Console | None = None) -> None:
    """Print what a sweep did: counts, the state of each learner's jobs, the failures."""
    console = console or Console()
    state = "[yellow]interrupted[/]" if summary.interrupted else "finished"
    console.print(
        f"Sweep '{summary.suite}' {state} in {summary.seconds:.1f} s: {summary.ok} ok, "
        f"{summary.failed} failed, {summary.skipped} already stored"
        + (f", {summary.abandoned} abandoned" if summary.interrupted else "")
        + f", of {summary.total} jobs. Store: {summary.store}",
        highlight=False,
        soft_wrap=True,
    )
    table = Table(title="jobs in the store, by learner", title_justify="left")
    for column in ("learner", "ok", "failed", "missing"):
        table.add_column(column, justify="left" if column == "learner" else "right")
    for label, counts in summary.by_label.items():
        table.add_row(label, *(str(counts.get(k, 0)) for k in ("ok", "failed", "missing")))
    console.print(table)
    if summary.failures:
        failed = Table(title="failed in this run", title_justify="left")
        for column in ("job", "key", "error"):
            failed.add_column(column)
        for failure in summary.failures[:LISTED_FAILURES]:
            failed.add_row(failure.job.describe(), failure.job.key, failure.error)
        console.print(failed)
        extra = len(summary.failures) - LISTED_FAILURES
        if extra > 0:
            console.print(f"... and {extra} more; `harness results export` has every traceback.")
    if summary.interrupted:
        console.print("Run the same command again to resume.")
