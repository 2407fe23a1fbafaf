from __future__ import annotations

import json

import numpy as np
import pytest

from harness import plugins
from harness.detection import detection_metrics
from harness.sweep.jobs import Job
from harness.sweep.row import COLUMN_NAMES, TIMING_COLUMNS
from harness.sweep.worker import run_job


def fake_job(n_corrupted=2, seed=0, **options):
    corruption = "action-flip" if n_corrupted else "none"
    return Job(
        "t", "gridworld", "fake", "sweep-fake", options, corruption, {}, 3, n_corrupted, seed, 4, 0
    )


def test_a_job_row_holds_metrics_detection_and_versions():
    row = run_job(fake_job())
    assert set(row) == set(COLUMN_NAMES)
    assert row["status"] == "ok" and row["traceback"] is None
    assert (row["env"], row["learner"], row["label"], row["corruption"]) == (
        "gridworld",
        "sweep-fake",
        "fake",
        "action-flip",
    )
    assert (row["n_clean"], row["n_corrupted"], row["share"], row["seed"]) == (3, 2, 0.4, 0)
    assert json.loads(row["corrupted_labels"]) == [False, False, False, True, True]
    weights, labels = json.loads(row["weights"]), json.loads(row["corrupted_labels"])
    assert len(weights) == 5 and weights[3] == 0.0  # a flipped demo disagrees with the majority
    expected = detection_metrics(np.array(weights), np.array(labels))
    assert (row["precision"], row["recall"], row["auroc"]) == (
        expected.precision,
        expected.recall,
        expected.auroc,
    )
    returns = json.loads(row["episode_returns"])
    assert len(returns) == 4 and row["mean_return"] == sum(returns) / 4
    reference = plugins.get_env("gridworld").reference
    if reference is not None:
        assert row["normalized_return"] == reference.normalize(row["mean_return"])
    assert (row["learner_distribution"], row["learner_version"]) == ("sweep-fakes", "1.0")
    versions = json.loads(row["versions"])
    assert versions["sweep-fakes"] == "1.0" and versions["harness"] == row["harness_version"]
    assert {"numpy", "torch", "gymnasium", "imitation", "python"} <= set(versions)
    assert json.loads(row["diagnostics"])["states_seen"] > 0
    assert set(json.loads(row["timings"])) == {
        "demos",
        "corruption",
        "fit",
        "evaluate",
        "job",
        "cpu",
    }


def test_the_same_job_gives_the_same_numbers():
    first, second = run_job(fake_job(seed=3)), run_job(fake_job(seed=3))
    assert {k: v for k, v in first.items() if k not in TIMING_COLUMNS} == {
        k: v for k, v in second.items() if k not in TIMING_COLUMNS
    }


def test_a_worker_makes_a_dataset_once_and_hands_each_job_its_own_copy(monkeypatch):
    import harness.demos
    from harness.sweep import worker

    monkeypatch.setattr(worker, "_datasets", worker.OrderedDict())
    real_generate, calls = harness.demos.generate, []

    def counting_generate(spec, n, *, seed):
        calls.append((spec.name, n, seed))
        return real_generate(spec, n, seed=seed)

    monkeypatch.setattr(harness.demos, "generate", counting_generate)

    def numbers(row):
        return {k: v for k, v in row.items() if k not in TIMING_COLUMNS}

    first = run_job(fake_job(seed=5))
    clean_key = ("gridworld", 3, 5)
    assert calls == [clean_key] and len(worker._datasets) == 2  # clean, and flipped
    # A learner writing into its data cannot reach the next job's copy.
    handed = worker._cached(clean_key, lambda: None)
    handed.trajectories[0].acts[:] = 3
    kept = worker._datasets[clean_key].trajectories[0].acts
    assert not np.array_equal(handed.trajectories[0].acts, kept)
    second = run_job(fake_job(seed=5))
    assert run_job(fake_job(n_corrupted=1, seed=5))["status"] == "ok"  # same clean data
    assert calls == [clean_key] and numbers(second) == numbers(first)
    worker._datasets.clear()
    assert numbers(run_job(fake_job(seed=5))) == numbers(first) and len(calls) == 2
    # Only the newest datasets are kept.
    for seed in range(10, 10 + worker.CACHED_DATASETS):
        run_job(fake_job(n_corrupted=0, seed=seed))
    assert len(worker._datasets) == worker.CACHED_DATASETS and clean_key not in worker._datasets


def test_a_clean_job_skips_the_corruption():
    row = run_job(fake_job(n_corrupted=0))
    assert row["status"] == "ok" and row["corruption"] == "none"
    assert json.loads(row["corrupted_labels"]) == [False, False, False]
    assert row["recall"] is None and row["auroc"] is None  # undefined without corrupted data
    assert "corruption" not in json.loads(row["timings"])


def test_a_learner_that_raises_gives_a_failed_row_with_its_traceback():
    row = run_job(fake_job(mode="raise"))
    assert row["status"] == "failed"
    assert row["traceback"].startswith("Traceback (most recent call last):")
    assert row["traceback"].rstrip().endswith("RuntimeError: fake learner failed on purpose")
    assert row["mean_return"] is None and row["weights"] is None
    assert (row["job_key"], row["label"], row["learner_version"]) == (
        fake_job(mode="raise").key,
        "fake",
        "1.0",
    )
    assert set(json.loads(row["timings"])) == {"demos", "corruption", "job", "cpu"}


def test_a_learner_over_its_step_budget_fails():
    row = run_job(fake_job(env_steps=5))
    assert row["status"] == "failed"
    assert (
        row["traceback"]
        .rstrip()
        .endswith(
            "BudgetExceededError: Learner 'sweep-fake' took 5 environment steps; its "
            "env_step_budget is 0."
        )
    )


class _RecordingLibc:
    """Stands in for the C library: records the ``mallopt`` calls a job makes."""

    def __init__(self) -> None:
        self.calls: list[tuple[int, int]] = []

    def mallopt(self, parameter: int, value: int) -> int:
        self.calls.append((parameter, value))
        return 1


@pytest.fixture
def fresh_allocator_setting():
    """A process whose allocator setting is not applied yet (and is again afterwards)."""
    from harness.sweep import worker

    run_job(fake_job())  # imports done before ctypes.CDLL is replaced for everyone
    worker.keep_freed_memory.cache_clear()
    yield worker
    worker.keep_freed_memory.cache_clear()


def test_a_job_sets_the_allocator_to_keep_freed_memory(monkeypatch, fresh_allocator_setting):
    libc = _RecordingLibc()
    monkeypatch.setattr(fresh_allocator_setting.ctypes, "CDLL", lambda name: libc)
    assert run_job(fake_job())["status"] == "ok"
    assert run_job(fake_job(seed=1))["status"] == "ok"
    # Once per process: M_TRIM_THRESHOLD 64 MB, M_TOP_PAD 16 MB, M_MMAP_THRESHOLD 32 MB
    # (glibc's malloc.h numbers).
    assert libc.calls == [(-1, 64 * 2**20), (-2, 16 * 2**20), (-3, 32 * 2**20)]


def test_a_job_runs_where_the_c_library_has_no_mallopt(monkeypatch, fresh_allocator_setting):
    def no_glibc(name):
        raise OSError("dlopen: not found")

    monkeypatch.setattr(fresh_allocator_setting.ctypes, "CDLL", no_glibc)
    assert run_job(fake_job())["status"] == "ok"
    fresh_allocator_setting.keep_freed_memory.cache_clear()
    # A C library without mallopt.
    monkeypatch.setattr(fresh_allocator_setting.ctypes, "CDLL", lambda name: object())
    assert run_job(fake_job())["status"] == "ok"
