from __future__ import annotations

import csv
import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from harness.cli import main
from harness.sweep.row import TIMING_COLUMNS
from harness.sweep.store import read_rows
from harness.sweep.suites import load_suite
from harness.sweep.worker import run_job

SUITE = """
name = "cli-test"
envs = ["gridworld"]
corruptions = ["action-flip"]
n_clean = 3
n_corrupted = [0, 2]
seeds = {start = 0, stop = 9}
eval_episodes = 2

[learners.a]
learner = "sweep-fake"
sleep = 0.2

[learners.b]
learner = "sweep-fake"
sleep = 0.25
"""
# A shell starts background commands with Ctrl-C ignored, and the sweep then
# keeps ignoring it (by design); the sweeps here get it back, as a job typed
# in a terminal has it, so the tests mean the same from any shell.
RUN = (
    "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
    "from harness.cli import main; sys.exit(main())"
)


def numbers(rows):
    return {r["job_key"]: {k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows}


def stored(store: Path) -> int:
    if not store.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=5) as c:
            return c.execute("SELECT count(*) FROM results").fetchone()[0]
    except sqlite3.OperationalError:  # the tables are not created yet
        return 0


def live_members(group: int) -> list[int]:
    """Processes of a process group that are still running (not zombies)."""
    members = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == group and fields[0] != "Z":
                members.append(int(entry.name))
    return members


def start(args, log, script=RUN):
    return subprocess.Popen(
        [sys.executable, "-c", script, *args],
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=True,  # its own process group, like a job in a terminal
    )


def stop_when(process, store, rows, sig, *, group=True):
    deadline = time.monotonic() + 120
    while stored(store) < rows:
        assert process.poll() is None, "the sweep ended before it could be stopped"
        assert time.monotonic() < deadline
        time.sleep(0.02)
    if group:
        os.killpg(process.pid, sig)
    else:
        os.kill(process.pid, sig)
    code = process.wait(timeout=60)
    deadline = time.monotonic() + 15
    while live_members(process.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert live_members(process.pid) == [], "worker processes outlived their driver"
    return code


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to find orphaned workers")
def test_interrupt_then_sigkill_then_resume_runs_every_job_once(tmp_path):
    suite, store, log_path = tmp_path / "s.toml", tmp_path / "s.sqlite", tmp_path / "log"
    suite.write_text(SUITE)
    args = ["run", "--suite", str(suite), "--store", str(store), "--workers", "2", "--no-progress"]
    total = len(load_suite(suite).jobs())
    assert total == 36
    try:
        with log_path.open("w") as log:
            # Ctrl-C in a terminal signals the whole foreground process group.
            first = start(args, log)
            assert stop_when(first, store, 4, signal.SIGINT) == 130
            after_interrupt = stored(store)
            second = start(args, log)
            assert stop_when(second, store, after_interrupt + 4, signal.SIGKILL) == -signal.SIGKILL
            after_kill = stored(store)
            assert after_interrupt < after_kill < total
            third = start(args, log)
            assert third.wait(timeout=300) == 0
    finally:
        for process in [p for p in locals().values() if isinstance(p, subprocess.Popen)]:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
    log = log_path.read_text()
    assert "Sweep 'cli-test' interrupted" in log and "Run the same command again to resume." in log
    assert f"{after_kill} of {total} jobs are already in {store}; skipping them." in log
    rows = read_rows(store, decode=False)
    jobs = load_suite(suite).jobs()
    assert sorted(r["job_key"] for r in rows) == sorted(j.key for j in jobs)
    assert all(r["status"] == "ok" for r in rows)
    assert numbers(rows) == numbers(run_job(job) for job in jobs)


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to find orphaned workers")
def test_a_sweep_started_with_ctrl_c_ignored_keeps_ignoring_it(tmp_path):
    # As `nohup` or `cmd &` in a script start it: Ctrl-C at the terminal is
    # not meant for it, so the whole sweep still runs.
    suite, store, log_path = tmp_path / "s.toml", tmp_path / "s.sqlite", tmp_path / "log"
    suite.write_text(SUITE)
    args = ["run", "--suite", str(suite), "--store", str(store), "--workers", "2", "--no-progress"]
    ignoring = RUN.replace("signal.default_int_handler", "signal.SIG_IGN")
    with log_path.open("w") as log:
        process = start(args, log, ignoring)
        assert stop_when(process, store, 4, signal.SIGINT) == 0
    assert stored(store) == len(load_suite(suite).jobs())
    assert "interrupted" not in log_path.read_text()


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to find orphaned workers")
def test_sigterm_to_the_driver_alone_stops_the_sweep_and_its_workers(tmp_path):
    suite, store, log_path = tmp_path / "s.toml", tmp_path / "s.sqlite", tmp_path / "log"
    suite.write_text(SUITE)
    args = ["run", "--suite", str(suite), "--store", str(store), "--workers", "2", "--no-progress"]
    with log_path.open("w") as log:
        # `kill PID` or a cluster scheduler signals the driver, not its workers.
        process = start(args, log)
        try:
            assert stop_when(process, store, 2, signal.SIGTERM, group=False) == 130
        finally:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
    assert "Sweep 'cli-test' interrupted" in log_path.read_text()
    rows = read_rows(store, decode=False)
    assert 2 <= len(rows) < 36 and all(r["status"] == "ok" for r in rows)


def test_a_corrupted_store_stops_the_run_with_exit_2(tmp_path, capsys):
    store = tmp_path / "s.sqlite"
    store.write_text("not a database")
    code = main(["run", "--envs", "gridworld", "--learners", "sweep-fake", "--store", str(store)])
    assert code == 2
    assert capsys.readouterr().err == (
        f"harness run: error: {store} is not a SQLite database (it starts with b'not a "
        f"database'), so it is not a results store. It was left untouched; pass another "
        f"--store path.\n"
    )
    assert store.read_text() == "not a database"


def test_flags_dry_run_and_export(tmp_path, capsys):
    store, out = tmp_path / "s.sqlite", tmp_path / "rows.csv"
    flags = [
        "--envs", "gridworld", "--learners", "sweep-fake", "--corruptions", "action-flip",
        "--levels", "0,2", "--n-clean", "3", "--seeds", "0-1", "--eval-episodes", "2",
        "--opt", "sweep-fake.sleep=0", "--store", str(store),
    ]  # fmt: skip
    assert main(["run", *flags, "--dry-run"]) == 0
    listing = capsys.readouterr().out.splitlines()
    assert listing[-1] == f"4 of 4 jobs to run into {store}."
    assert re.fullmatch(r"[0-9a-f]{16}  gridworld sweep-fake none 0\+3 seed 0", listing[0])
    assert not store.exists()
    assert main(["run", *flags, "--workers", "1", "--no-progress"]) == 0
    assert "Sweep 'cli' finished" in capsys.readouterr().out
    assert main(["results", "export", "--store", str(store), "--out", str(out)]) == 0
    assert capsys.readouterr().out == f"Wrote 4 rows of {store} to {out}.\n"
    with out.open() as f:
        rows = list(csv.DictReader(f))
    assert sorted((r["seed"], r["corruption"], r["learner_options"]) for r in rows) == [
        ("0", "action-flip", '{"sleep":0.0}'),
        ("0", "none", '{"sleep":0.0}'),
        ("1", "action-flip", '{"sleep":0.0}'),
        ("1", "none", '{"sleep":0.0}'),
    ]
    assert main(["run", *flags, "--dry-run"]) == 0
    assert capsys.readouterr().out == f"0 of 4 jobs to run into {store}.\n"
    assert main(["results", "summary", "--store", str(store)]) == 0
    summary = capsys.readouterr().out
    assert "4 jobs" in summary
    assert re.search(r"│ cli\s+│ gridworld\s+│ sweep-fake\s+│\s+4 │\s+0 │", summary)


def test_export_of_a_missing_store_fails(tmp_path, capsys):
    code = main(["results", "export", "--store", str(tmp_path / "x"), "--out", str(tmp_path / "o")])
    assert code == 2
    assert (
        capsys.readouterr().err
        == f"harness results: error: No results store at {tmp_path / 'x'}.\n"
    )


def test_learners_flag_keeps_a_suites_labels_and_options(capsys):
    """`--suite paper --learners rment-m10,bc` runs the suite's M = 10, not a default rment."""
    assert main(["run", "--suite", "paper", "--learners", "rment-m10,bc", "--dry-run"]) == 0
    listing = capsys.readouterr().out.splitlines()
    paper = {j.key: j for j in load_suite("paper").jobs()}
    keys = [line.split()[0] for line in listing[:-1]]
    assert len(keys) == 570 and all(key in paper for key in keys)
    assert {paper[key].label for key in keys} == {"rment-m10", "bc"}
    assert {dict(paper[key].learner_options).get("M") for key in keys} == {10, None}
