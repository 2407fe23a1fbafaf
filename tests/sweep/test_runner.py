from __future__ import annotations

import io
import re

from rich.console import Console

from harness.sweep.executors import Executor, LocalExecutor
from harness.sweep.row import TIMING_COLUMNS
from harness.sweep.runner import print_summary, run_sweep
from harness.sweep.spec import spec_from_mapping
from harness.sweep.store import read_rows
from harness.sweep.worker import run_job


class InlineExecutor(Executor):
    """Runs each job in this process when waited on; optionally Ctrl-C after some rows."""

    slots = 2

    def __init__(self, interrupt_after=None):
        super().__init__()
        self.queue, self.done, self.interrupt_after = [], 0, interrupt_after
        self.shut = False

    def submit(self, job):
        self.queue.append(job)

    def wait(self, timeout):
        if self.interrupt_after is not None and self.done >= self.interrupt_after:
            raise KeyboardInterrupt
        job = self.queue.pop(0)
        self.done += 1
        return [run_job(job)]

    @property
    def running(self):
        return len(self.queue)

    def shutdown(self):
        self.shut = True


def numbers(rows):
    return {r["job_key"]: {k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows}


def quiet():
    return Console(file=io.StringIO(), width=200)


def test_rerunning_skips_finished_jobs_and_retry_reruns_failed_ones(tmp_path, suite):
    store = tmp_path / "s.sqlite"
    spec = spec_from_mapping(
        suite(
            learners={
                "ok": {"learner": "sweep-fake"},
                "bad": {"learner": "sweep-fake", "mode": "raise"},
            }
        )
    )
    first = run_sweep(spec, store, executor=InlineExecutor(), console=quiet())
    assert (first.total, first.ok, first.failed, first.skipped, first.exit_code) == (8, 4, 4, 0, 1)
    assert first.by_label == {"ok": {"ok": 4}, "bad": {"failed": 4}}
    assert {f.error for f in first.failures} == {"RuntimeError: fake learner failed on purpose"}
    rows = read_rows(store)
    again = run_sweep(spec, store, executor=InlineExecutor(), console=quiet())
    assert (again.ok, again.failed, again.skipped) == (0, 0, 8)
    retried = run_sweep(spec, store, executor=InlineExecutor(), retry_failed=True, console=quiet())
    assert (retried.ok, retried.failed, retried.skipped) == (0, 4, 4)
    assert len(read_rows(store)) == 8
    ok_rows = lambda rs: numbers([r for r in rs if r["status"] == "ok"])  # noqa: E731
    assert ok_rows(read_rows(store)) == ok_rows(rows)


def test_ctrl_c_keeps_finished_rows_and_resumes(tmp_path, suite):
    store, spec = tmp_path / "s.sqlite", spec_from_mapping(suite())
    executor = InlineExecutor(interrupt_after=2)
    out = quiet()
    summary = run_sweep(spec, store, executor=executor, console=out)
    assert executor.shut
    assert (summary.interrupted, summary.ok, summary.abandoned, summary.exit_code) == (
        True,
        2,
        2,
        130,
    )
    assert len(read_rows(store)) == 2
    print_summary(summary, out)
    text = out.file.getvalue()
    assert (
        "Sweep 't' interrupted" in text and "2 ok, 0 failed, 0 already stored, 2 abandoned" in text
    )
    assert "Run the same command again to resume." in text
    resumed = run_sweep(spec, store, executor=InlineExecutor(), console=quiet())
    assert (resumed.ok, resumed.skipped, resumed.exit_code) == (2, 2, 0)
    whole = tmp_path / "whole.sqlite"
    run_sweep(spec, whole, executor=InlineExecutor(), console=quiet())
    assert numbers(read_rows(store)) == numbers(read_rows(whole))


def test_local_workers_record_raising_hanging_and_dying_jobs(tmp_path, suite):
    # The killed workers' jobs come last, so no replacement worker has to start.
    learners = {
        "ok": {"learner": "sweep-fake"},
        "raises": {"learner": "sweep-fake", "mode": "raise"},
        "ok-too": {"learner": "sweep-fake", "sleep": 0.01},
        "hangs": {"learner": "sweep-fake", "mode": "hang"},
        "dies": {"learner": "sweep-fake", "mode": "die"},
    }
    spec = spec_from_mapping(suite(learners=learners, seeds=[0], n_corrupted=[0]))
    store, out = tmp_path / "s.sqlite", quiet()
    summary = run_sweep(
        spec, store, executor=LocalExecutor(workers=2, job_timeout=3), console=out, progress=True
    )
    assert (summary.ok, summary.failed) == (2, 3)
    rows = {r["label"]: r for r in read_rows(store)}
    raw = {r["label"]: r for r in read_rows(store, decode=False)}
    assert (
        rows["raises"]["traceback"]
        .rstrip()
        .endswith("RuntimeError: fake learner failed on purpose")
    )
    hangs, dies = rows["hangs"], rows["dies"]
    assert hangs["traceback"] == (
        f"TimeoutError: job {hangs['job_key']} (gridworld hangs none 0+3 seed 0) ran longer than "
        f"its timeout of 3 s; its worker was killed."
    )
    assert dies["traceback"] == (
        f"WorkerDiedError: the worker process running job {dies['job_key']} (gridworld dies none "
        f"0+3 seed 0) was killed by signal SIGKILL before the job finished (out of memory, a "
        f"crash in native code, or a kill)."
    )
    assert all(r["learner_version"] == "1.0" and r["started_at"] for r in rows.values())
    jobs = {j.label: j for j in spec.jobs()}
    for label in ("ok", "ok-too"):
        assert numbers([raw[label]]) == numbers([run_job(jobs[label])])
    text = out.file.getvalue()
    assert re.search(r"failed gridworld hangs none 0\+3 seed 0: TimeoutError", text)
