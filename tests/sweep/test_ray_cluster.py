"""A real two-node Ray cluster on this machine loses a node in the middle of a sweep.

The cluster is started with ``ray start`` (a head of one CPU, then a second
node of two CPUs joining it), on free ports and in a temporary directory of
its own. The sweep runs on it through ``--ray-address``; once jobs are running
the second node's raylet is killed. Its jobs come back as failed rows
(``WorkerDiedError``: the executor never reruns a job behind the sweep's
back), ``--retry-failed`` runs them on the head, and then every job has
exactly one row, with the numbers the local executor gives.

Cleanup stops exactly the processes of this cluster (found by its temporary
directory and ports in their command lines), never with ``ray stop``, which
would stop every Ray instance on the machine.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest
from rich.console import Console

from harness.cli import main
from harness.sweep.executors import LocalExecutor
from harness.sweep.row import TIMING_COLUMNS
from harness.sweep.runner import run_sweep
from harness.sweep.spec import spec_from_mapping
from harness.sweep.store import read_rows

ray = pytest.importorskip("ray")
# One xdist worker runs both Ray modules (pyproject.toml addopts).
pytestmark = [pytest.mark.ray_cluster, pytest.mark.xdist_group("ray")]

RAY = str(Path(sys.executable).with_name("ray"))
#: Longest a cluster step may take on a loaded machine before the test gives up.
STEP_TIMEOUT = 90
#: How long each job runs: long enough that a worker of the killed node notices
#: its raylet is gone (about a second) before its job could finish.
JOB_SECONDS = 6.0


def free_ports(count: int) -> list[int]:
    sockets = [socket.socket() for _ in range(count)]
    try:
        for s in sockets:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in sockets]
    finally:
        for s in sockets:
            s.close()


def processes_with(*needles: str) -> dict[int, str]:
    """Running processes whose command line contains one of ``needles``, by pid."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        with contextlib.suppress(OSError):
            command = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            status = (entry / "stat").read_text().rsplit(")", 1)[-1].split()[0]
            if status != "Z" and any(n in command for n in needles):
                found[int(entry.name)] = command
    return found


def kill(pids) -> None:
    for sig in (signal.SIGTERM, signal.SIGKILL):
        for pid in pids:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, sig)
        time.sleep(1)


class Cluster:
    """A head and a second node started with ``ray start``; :meth:`stop` ends both."""

    def __init__(self) -> None:
        # Short: Ray puts Unix sockets under it, and their paths have a length limit.
        self.temp_dir = tempfile.mkdtemp(prefix="rayc-", dir="/tmp")
        self.gcs_port, self.node_port, self.object_port, self.client_port = free_ports(4)
        self.address = f"127.0.0.1:{self.gcs_port}"
        self.marks = (self.temp_dir, f"127.0.0.1:{self.gcs_port}", f"port={self.gcs_port}")

    def _ray(self, *args: str) -> None:
        env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
        done = subprocess.run(
            [RAY, *args], env=env, timeout=STEP_TIMEOUT, capture_output=True, text=True
        )
        if done.returncode != 0:
            raise RuntimeError(f"ray {' '.join(args)} failed:\n{done.stdout}\n{done.stderr}")

    def start(self) -> None:
        self._ray(
            "start", "--head", "--node-ip-address=127.0.0.1", f"--port={self.gcs_port}",
            f"--ray-client-server-port={self.client_port}", "--num-cpus=1",
            "--include-dashboard=false", f"--temp-dir={self.temp_dir}", "--disable-usage-stats",
        )  # fmt: skip
        self._ray(
            "start", f"--address={self.address}", "--node-ip-address=127.0.0.1", "--num-cpus=2",
            f"--node-manager-port={self.node_port}", f"--object-manager-port={self.object_port}",
        )  # fmt: skip

    def second_raylet(self) -> list[int]:
        """The pid of the second node's raylet (the one on its node-manager port)."""
        mark = f"--node_manager_port={self.node_port}"
        return [pid for pid, cmd in processes_with(mark).items() if "raylet" in cmd]

    def stop(self) -> None:
        kill(processes_with(*self.marks))
        shutil.rmtree(self.temp_dir, ignore_errors=True)


@pytest.fixture
def cluster(monkeypatch):
    if ray.is_initialized():
        ray.shutdown()
    # A throwaway cluster on 127.0.0.1: no token, so no credential is written or read.
    monkeypatch.setenv("RAY_AUTH_MODE", "disabled")
    started = Cluster()
    try:
        started.start()
        yield started
    finally:
        if ray.is_initialized():
            ray.shutdown()
        started.stop()


def numbers(rows):
    return {r["job_key"]: {k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows}


def _rows_stored(store: Path) -> int:
    with contextlib.suppress(Exception):
        return len(read_rows(store, decode=False))
    return 0


def test_a_sweep_survives_losing_a_node(tmp_path, suite, cluster) -> None:
    spec = spec_from_mapping(
        suite(
            learners={"fake": {"learner": "sweep-fake", "sleep": JOB_SECONDS}},
            n_corrupted=[0, 2],
            seeds=[0, 1, 2],
        )
    )
    store = tmp_path / "cluster.sqlite"
    killed: list[int] = []

    def kill_second_node() -> None:
        # Half a job after the first row: the warm-up is over, the first jobs (which
        # started together) are done, and the second node is in the middle of the next.
        deadline = time.monotonic() + 4 * STEP_TIMEOUT
        while _rows_stored(store) < 1 and time.monotonic() < deadline:
            time.sleep(0.2)
        time.sleep(JOB_SECONDS / 2)
        killed.extend(cluster.second_raylet())
        kill(killed)

    killer = threading.Thread(target=kill_second_node, daemon=True)
    killer.start()
    first = run_sweep(
        spec,
        store,
        executor="ray",
        ray_address=cluster.address,
        console=Console(file=io.StringIO()),
        progress=False,
    )
    killer.join(timeout=STEP_TIMEOUT)
    assert len(killed) == 1, "the second node's raylet was not found"
    lost = [r for r in read_rows(store) if r["status"] == "failed"]
    assert first.ok + first.failed == len(spec.jobs()) == 6
    assert lost, "no job ran on the second node when it was killed"
    assert all(r["traceback"].startswith("WorkerDiedError: Ray lost job") for r in lost)
    retried = run_sweep(
        spec,
        store,
        executor="ray",
        ray_address=cluster.address,
        retry_failed=True,
        console=Console(file=io.StringIO()),
        progress=False,
    )
    assert (retried.ok, retried.failed, retried.skipped) == (len(lost), 0, 6 - len(lost))
    on_cluster = read_rows(store, decode=False)
    assert sorted(r["job_key"] for r in on_cluster) == sorted(j.key for j in spec.jobs())
    assert all(r["status"] == "ok" for r in on_cluster)
    local = tmp_path / "local.sqlite"
    run_sweep(spec, local, executor=LocalExecutor(3), console=Console(file=io.StringIO()))
    assert numbers(on_cluster) == numbers(read_rows(local, decode=False))
    # The CLI reads the same store: every job is there once, none failed.
    assert main(["results", "summary", "--store", str(store)]) == 0
