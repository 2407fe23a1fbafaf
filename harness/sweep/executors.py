"""Where jobs run: a pool of local worker processes, or Ray tasks.

An executor takes jobs with :meth:`Executor.submit` and hands back finished
rows from :meth:`Executor.wait`. It turns every way a job can end into a row:
the job's own row (``ok``, or ``failed`` when it raised), or a ``failed`` row
that it makes itself when the job ran past its timeout (the worker is killed)
or its worker process died. So a sweep goes on whatever one job does.

Both executors run :func:`harness.sweep.worker.run_job`, which derives every
random choice from the job's seed, so they give the same numbers.
"""

from __future__ import annotations

import abc
import contextlib
import multiprocessing
import os
import signal
import threading
import time
from collections import deque
from dataclasses import dataclass
from multiprocessing.connection import Connection
from multiprocessing.connection import wait as wait_for
from typing import Any

from harness.sweep.jobs import Job
from harness.sweep.row import failed_row, now

#: Thread counts of the numerical libraries in a worker: one per worker, so
#: that N workers use N cores instead of fighting over them.
SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


#: Worker processes that may die before becoming ready before the pool gives up.
MAX_STARTUP_FAILURES = 3


class WorkerStartupError(RuntimeError):
    """Worker processes keep dying before they can take a job."""


def default_workers() -> int:
    """Return the number of cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def timeout_message(job: Job, timeout: float) -> str:
    """Return the traceback text of a job that ran past its timeout."""
    return (
        f"TimeoutError: job {job.key} ({job.describe()}) ran longer than its timeout of "
        f"{timeout:g} s; its worker was killed."
    )


class Executor(abc.ABC):
    """Runs jobs concurrently and reports each one's row exactly once.

    Args:
        job_timeout: Seconds a job may run before it is stopped and recorded
            failed; ``None`` for no limit.

    """

    #: How many jobs run at once.
    slots: int

    def __init__(self, job_timeout: float | None = None) -> None:
        self.job_timeout = job_timeout

    @property
    def capacity(self) -> int:
        """How many jobs the runner keeps submitted (running plus queued)."""
        return self.slots

    @abc.abstractmethod
    def submit(self, job: Job) -> None:
        """Queue ``job``; it starts when a worker is free."""

    @abc.abstractmethod
    def wait(self, timeout: float) -> list[dict[str, Any]]:
        """Wait at most ``timeout`` seconds and return the rows of the jobs that ended."""

    @property
    @abc.abstractmethod
    def running(self) -> int:
        """Jobs running now (not those queued)."""

    @abc.abstractmethod
    def shutdown(self) -> None:
        """Stop every worker; running jobs are abandoned without rows."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()


# Local processes ---------------------------------------------------------------------------


def _exit_with_parent(parent: int) -> None:
    # A driver killed by SIGKILL cannot stop its workers. Its fork server
    # exits when the driver does; the workers notice that they were orphaned
    # and exit too, so no job keeps running unobserved.
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:
            os._exit(1)


def _worker_main(connection: Connection) -> None:
    # Ctrl-C in a terminal reaches the whole process group; the driver decides.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_with_parent, args=(os.getppid(),), daemon=True).start()
    from harness.sweep import worker as job_module

    with contextlib.suppress(Exception):
        # A broken import shows up again, with its traceback, in the first job's row.
        job_module.warm_up()
    connection.send("ready")
    while True:
        try:
            job = connection.recv()
        except EOFError:
            return
        if job is None:
            return
        connection.send(job_module.run_job(job))


@dataclass
class _Worker:
    process: Any
    connection: Connection
    ready: bool = False
    job: Job | None = None
    started: float = 0.0
    started_at: str = ""


def _death_message(job: Job, exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            how = f"was killed by signal {signal.Signals(-exitcode).name}"
        except ValueError:
            how = f"was killed by signal {-exitcode}"
    else:
        how = f"exited with code {exitcode}"
    return (
        f"WorkerDiedError: the worker process running job {job.key} ({job.describe()}) {how} "
        f"before the job finished (out of memory, a crash in native code, or a kill)."
    )


def _worker_context() -> multiprocessing.context.BaseContext:
    from harness.sweep.worker import HEAVY_MODULES

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(list(HEAVY_MODULES))
    return context


class LocalExecutor(Executor):
    """A pool of worker processes on this machine, one job at a time each.

    Workers are forked from a ``forkserver`` process that imported the heavy
    libraries once (:data:`harness.sweep.worker.HEAVY_MODULES`), so a worker
    starts in milliseconds, shares no state with the driver (safe with torch
    and threads), and replacing a killed one is cheap. Each runs jobs until
    shut down. A worker whose job times out is killed; a dead worker is replaced.

    Args:
        workers: Number of worker processes; one per core by default.
        job_timeout: See :class:`Executor`. The clock starts when a ready
            worker receives the job, so worker start-up does not count.

    """

    def __init__(self, workers: int | None = None, job_timeout: float | None = None) -> None:
        super().__init__(job_timeout)
        self.slots = workers or default_workers()
        if self.slots < 1:
            raise ValueError(f"workers must be at least 1, got {workers}.")
        self._context = _worker_context()
        self._workers: list[_Worker] = []
        self._queue: deque[Job] = deque()
        self._startup_failures = 0

    def _start_worker(self) -> _Worker:
        ours, theirs = self._context.Pipe()
        process = self._context.Process(
            target=_worker_main, args=(theirs,), name="harness-sweep-worker"
        )
        saved = {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}
        os.environ.update({k: os.environ.get(k) or v for k, v in SINGLE_THREAD_ENV.items()})
        try:
            process.start()
        finally:
            for key, value in saved.items():
                if value is None:
                    os.environ.pop(key, None)
                else:
                    os.environ[key] = value
        theirs.close()
        worker = _Worker(process, ours)
        self._workers.append(worker)
        return worker

    @property
    def capacity(self) -> int:
        """Twice the workers: a freed worker gets its next job before the driver writes rows."""
        return 2 * self.slots

    @property
    def running(self) -> int:
        """Jobs running now."""
        return sum(w.job is not None for w in self._workers)

    def submit(self, job: Job) -> None:
        """Queue ``job``."""
        self._queue.append(job)
        self._dispatch()

    def _dispatch(self) -> None:
        for worker in list(self._workers):
            if worker.ready and worker.job is None and self._queue:
                job = self._queue.popleft()
                try:
                    worker.connection.send(job)
                except OSError:
                    # The worker died while idle, so the job never started:
                    # it waits for another worker.
                    self._queue.appendleft(job)
                    self._retire(worker, kill=True)
                    continue
                worker.job, worker.started, worker.started_at = job, time.monotonic(), now()
        # Workers still starting take queued jobs once they report ready.
        starting = sum(not w.ready for w in self._workers)
        while len(self._queue) > starting and len(self._workers) < self.slots:
            self._start_worker()
            starting += 1

    def _retire(self, worker: _Worker, *, kill: bool) -> None:
        if kill and worker.process.is_alive():
            worker.process.kill()
        worker.process.join(timeout=5)
        worker.connection.close()
        self._workers.remove(worker)

    def wait(self, timeout: float) -> list[dict[str, Any]]:
        """Wait for rows, enforcing timeouts and replacing dead workers."""
        deadline = time.monotonic() + timeout
        if self.job_timeout is not None:
            for worker in self._workers:
                if worker.job is not None:
                    deadline = min(deadline, worker.started + self.job_timeout)
        handles: list[Any] = [w.connection for w in self._workers]
        handles += [w.process.sentinel for w in self._workers]
        wait_for(handles, timeout=max(0.0, deadline - time.monotonic()))
        rows: list[dict[str, Any]] = []
        for worker in list(self._workers):
            rows.extend(self._collect(worker))
        self._dispatch()
        return rows

    def _collect(self, worker: _Worker) -> list[dict[str, Any]]:
        job = worker.job
        try:
            message = worker.connection.recv() if worker.connection.poll() else None
        except (EOFError, OSError):
            message = None
        if message == "ready":
            worker.ready = True
            return []
        if message is not None and job is not None:
            worker.job = None
            return [message]
        if not worker.process.is_alive():
            self._retire(worker, kill=False)
            if not worker.ready:
                self._startup_failures += 1
                if self._startup_failures >= MAX_STARTUP_FAILURES:
                    raise WorkerStartupError(
                        f"{self._startup_failures} worker processes died while starting (last "
                        f"exit code {worker.process.exitcode}); run `harness list` to check "
                        f"that the harness and its plugins import."
                    )
            if job is None:
                return []
            text = _death_message(job, worker.process.exitcode)
            return [failed_row(job, text, started_at=worker.started_at)]
        if (
            job is not None
            and self.job_timeout is not None
            and time.monotonic() - worker.started >= self.job_timeout
        ):
            self._retire(worker, kill=True)
            text = timeout_message(job, self.job_timeout)
            return [failed_row(job, text, started_at=worker.started_at)]
        return []

    def shutdown(self) -> None:
        """Stop idle workers politely and kill busy ones."""
        self._queue.clear()
        for worker in list(self._workers):
            busy = worker.job is not None or not worker.ready
            if not busy:
                with contextlib.suppress(OSError):
                    worker.connection.send(None)
            self._retire(worker, kill=busy)


# Ray ---------------------------------------------------------------------------------------


class RayExecutor(Executor):
    """Ray tasks of one CPU each, on an existing cluster or a local Ray instance.

    Every node must have the harness and the sweep's plugins installed (a
    plugin is found through its entry point in each worker).

    Args:
        address: Address of a running cluster (``"auto"``, ``"ray://host:10001"``);
            ``None`` starts a local instance (or uses one this process started).
        workers: Jobs in flight at once; by default the cluster's CPU count.
        job_timeout: See :class:`Executor`. The clock starts at submission;
            the executor starts and warms up one Ray worker per slot first, so
            it rarely includes a wait for a worker.

    """

    def __init__(
        self,
        address: str | None = None,
        workers: int | None = None,
        job_timeout: float | None = None,
    ) -> None:
        super().__init__(job_timeout)
        import ray

        from harness.sweep.worker import run_job, warm_up

        self._ray = ray
        self._started_ray = False
        if not ray.is_initialized():
            local = address is None
            ray.init(
                address=address,
                num_cpus=(workers or default_workers()) if local else None,
                include_dashboard=False,
                log_to_driver=False,
                configure_logging=False,
            )
            self._started_ray = True
        # max_retries=0: a job whose worker died is recorded failed, not rerun
        # behind the sweep's back.
        self._remote = ray.remote(num_cpus=1, max_retries=0)(run_job)
        self.slots = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        # Ray reuses a worker process for later tasks: warming one per slot
        # up front keeps the start-up imports out of the first jobs' timeouts.
        warm = ray.remote(num_cpus=1, max_retries=0)(warm_up)
        ray.get([warm.remote() for _ in range(self.slots)])
        self._flight: dict[Any, tuple[Job, float, str]] = {}

    @property
    def running(self) -> int:
        """Jobs submitted and not yet finished."""
        return len(self._flight)

    def submit(self, job: Job) -> None:
        """Start ``job`` as a Ray task."""
        self._flight[self._remote.remote(job)] = (job, time.monotonic(), now())

    def wait(self, timeout: float) -> list[dict[str, Any]]:
        """Wait for finished tasks, cancelling those past their timeout."""
        if not self._flight:
            time.sleep(timeout)
            return []
        refs = list(self._flight)
        limit = timeout
        if self.job_timeout is not None:
            first = min(started for _, started, _ in self._flight.values())
            limit = max(0.0, min(timeout, first + self.job_timeout - time.monotonic()))
        ready, _ = self._ray.wait(refs, num_returns=1, timeout=limit)
        if ready:
            ready, _ = self._ray.wait(refs, num_returns=len(refs), timeout=0)
        rows = [self._result(ref) for ref in ready]
        if self.job_timeout is not None:
            for ref, (job, started, started_at) in list(self._flight.items()):
                if time.monotonic() - started >= self.job_timeout:
                    self._ray.cancel(ref, force=True)
                    del self._flight[ref]
                    text = timeout_message(job, self.job_timeout)
                    rows.append(failed_row(job, text, started_at=started_at))
        return rows

    def _result(self, ref: Any) -> dict[str, Any]:
        job, _, started_at = self._flight.pop(ref)
        try:
            return self._ray.get(ref)
        except self._ray.exceptions.RayError as exc:
            # The task itself never raises (run_job catches everything), so
            # this is a lost worker or node.
            text = f"WorkerDiedError: Ray lost job {job.key} ({job.describe()}): {exc}"
            return failed_row(job, text, started_at=started_at)

    def shutdown(self) -> None:
        """Cancel the running tasks; stop Ray if this executor started it."""
        for ref in list(self._flight):
            with contextlib.suppress(Exception):
                self._ray.cancel(ref, force=True)
        self._flight.clear()
        if self._started_ray:
            self._ray.shutdown()
            self._started_ray = False


def make_executor(
    kind: str,
    *,
    workers: int | None = None,
    job_timeout: float | None = None,
    ray_address: str | None = None,
) -> Executor:
    """Return the executor named ``kind`` (``"local"`` or ``"ray"``)."""
    if kind == "local":
        if ray_address is not None:
            raise ValueError("--ray-address needs --executor ray.")
        return LocalExecutor(workers, job_timeout)
    if kind == "ray":
        try:
            import ray  # noqa: F401
        except ImportError as exc:
            raise ValueError(
                "The Ray executor needs Ray: pip install 'robust-il-harness[ray]'."
            ) from exc
        return RayExecutor(ray_address, workers, job_timeout)
    raise ValueError(f"Unknown executor '{kind}'; choose 'local' or 'ray'.")
