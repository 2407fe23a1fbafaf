from __future__ import annotations

import io

import pytest
from rich.console import Console

from harness.sweep.executors import LocalExecutor, RayExecutor
from harness.sweep.row import TIMING_COLUMNS
from harness.sweep.runner import run_sweep
from harness.sweep.spec import spec_from_mapping
from harness.sweep.store import read_rows

ray = pytest.importorskip("ray")
# One xdist worker runs both Ray modules (pyproject.toml addopts).
pytestmark = pytest.mark.xdist_group("ray")


def numbers(rows):
    return {r["job_key"]: {k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows}


@pytest.fixture
def local_ray():
    """A Ray instance of two CPUs started by the test (workers inherit PYTHONPATH)."""
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


def test_ray_rows_are_identical_to_local_rows(tmp_path, suite, local_ray):
    learners = {
        "fake": {"learner": "sweep-fake"},
        "raises": {"learner": "sweep-fake", "mode": "raise"},
        "hangs": {"learner": "sweep-fake", "mode": "hang", "only_seed": 0},
        "dies": {"learner": "sweep-fake", "mode": "die", "only_seed": 1},
    }
    spec = spec_from_mapping(suite(learners=learners, seeds=[0, 1], n_corrupted=[0]))
    console = Console(file=io.StringIO())
    on_ray = run_sweep(
        spec, tmp_path / "ray.sqlite", executor=RayExecutor(job_timeout=5), console=console
    )
    assert ray.is_initialized()  # the executor leaves a Ray instance it did not start running
    local = run_sweep(
        spec, tmp_path / "local.sqlite", executor=LocalExecutor(2, job_timeout=5), console=console
    )
    assert (on_ray.ok, on_ray.failed) == (local.ok, local.failed) == (4, 4)
    ray_rows, local_rows = (
        read_rows(tmp_path / name, decode=False) for name in ("ray.sqlite", "local.sqlite")
    )
    failed = {(r["label"], r["seed"]): r["traceback"] for r in ray_rows if r["status"] == "failed"}
    assert set(failed) == {("raises", 0), ("raises", 1), ("hangs", 0), ("dies", 1)}
    assert "ran longer than its timeout of 5 s; its worker was killed." in failed[("hangs", 0)]
    assert failed[("dies", 1)].startswith("WorkerDiedError: Ray lost job")
    # Ray words a lost worker its own way; everything else is identical.
    for row in ray_rows + local_rows:
        if row["traceback"] and row["traceback"].startswith("WorkerDiedError"):
            row["traceback"] = "WorkerDiedError"
    assert numbers(ray_rows) == numbers(local_rows)
