"""The CPU time a sweep's pending jobs need, from its stored rows (harness.sweep.estimate)."""

from __future__ import annotations

import statistics

from harness.cli import main
from harness.sweep.estimate import LabelEstimate, estimate_cpu, median_cpu_seconds
from harness.sweep.jobs import Job
from harness.sweep.store import read_rows


def job(env: str, label: str, seed: int) -> Job:
    return Job(
        suite="s", env=env, label=label, learner=label, learner_options={},
        corruption="none", corruption_options={}, n_clean=3, n_corrupted=0, seed=seed,
        eval_episodes=2, env_step_budget=0,
    )  # fmt: skip


def row(env: str, label: str, cpu: float | None, status: str = "ok") -> dict:
    return {"env": env, "label": label, "status": status, "timings": {"cpu": cpu, "job": 99.0}}


def test_each_group_is_taken_at_the_median_of_its_ok_rows():
    rows = [
        row("gridworld", "bc", 1.0),
        row("gridworld", "bc", 10.0),
        row("gridworld", "bc", 2.0),
        row("gridworld", "bc", 500.0, status="failed"),
        row("gridworld", "bc", None),
        {"env": "gridworld", "label": "bc", "status": "ok", "timings": None},
        row("gridworld", "rment", 3.0),
        row("gridworld", "rment", 5.0),
        row("cartpole", "bc", 7.0),
    ]
    assert median_cpu_seconds(rows) == {
        ("gridworld", "bc"): 2.0,
        ("gridworld", "rment"): 4.0,
        ("cartpole", "bc"): 7.0,
    }


def test_a_pending_job_without_a_row_of_its_env_and_label_is_counted_apart():
    medians = {("gridworld", "bc"): 2.0, ("gridworld", "rment"): 4.0, ("cartpole", "bc"): 7.0}
    pending = [
        job("gridworld", "rment", 0),
        job("gridworld", "bc", 0),
        job("gridworld", "bc", 1),
        job("cartpole", "bc", 0),
        job("lunarlander", "bc", 0),
        job("cartpole", "rment", 0),
        job("gridworld", "fem", 0),
    ]
    assert estimate_cpu(pending, medians) == [
        LabelEstimate("rment", jobs=2, measured_jobs=1, cpu_seconds=4.0),
        LabelEstimate("bc", jobs=4, measured_jobs=3, cpu_seconds=11.0),
        LabelEstimate("fem", jobs=1, measured_jobs=0, cpu_seconds=0.0),
    ]


def test_dry_run_prints_the_cpu_time_left_by_label(tmp_path, capsys):
    store = tmp_path / "s.sqlite"
    flags = [
        "--learners", "sweep-fake", "--corruptions", "action-flip", "--levels", "0",
        "--n-clean", "3", "--eval-episodes", "2", "--opt", "sweep-fake.sleep=0",
        "--store", str(store),
    ]  # fmt: skip
    assert main(["run", "--envs", "gridworld", "--seeds", "0-1", *flags, "--no-progress"]) == 0
    capsys.readouterr()
    median = statistics.median(r["timings"]["cpu"] for r in read_rows(store))

    dry = ["run", "--envs", "gridworld,cartpole", "--seeds", "0-4", *flags, "--dry-run"]
    assert main(dry) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[-4:] == [
        f"8 of 10 jobs to run into {store}.",
        "CPU time left, each job taken at the median CPU time of the ok rows of its "
        f"environment and label in {store}:",
        f"  sweep-fake            8 jobs  {3 * median / 3600:.1f} CPU-hours for 3, "
        "5 with no such row",
        f"  total: {3 * median / 3600:.1f} CPU-hours, and 5 jobs with no such row to "
        "measure them by.",
    ]

    other = tmp_path / "other.sqlite"
    assert main(["run", "--envs", "cartpole", "--seeds", "0", *flags, "--dry-run"]) == 0
    assert "CPU time left" in capsys.readouterr().out
    redirected = ["run", "--envs", "cartpole", "--seeds", "0", *flags[:-1], str(other)]
    assert main([*redirected, "--dry-run", "--estimate-from", str(store)]) == 0
    assert capsys.readouterr().out.splitlines()[-2:] == [
        "  sweep-fake            1 jobs  no such row",
        "  total: 0.0 CPU-hours, and 1 jobs with no such row to measure them by.",
    ]
    assert main([*redirected, "--dry-run"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == f"1 of 1 jobs to run into {other}."


def test_a_missing_estimate_store_is_an_error_before_any_listing(tmp_path, capsys):
    missing = tmp_path / "none.sqlite"
    flags = ["--envs", "gridworld", "--learners", "sweep-fake", "--store", str(tmp_path / "s")]
    assert main(["run", *flags, "--dry-run", "--estimate-from", str(missing)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err == f"harness run: error: No results store at {missing}.\n"
