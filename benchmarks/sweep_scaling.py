"""Sweep throughput with 1 and 2 local workers, and the harness's own overhead per job.

Runs the same RM-ENT sweep (grid world and MountainCar, two corruptions at
three levels) with 1 and then 2 worker processes and prints:

* the speed-up of 2 workers over 1, over the whole run (``wall``, which
  includes starting the worker pool once) and over the span from the first
  job's start to the last job's end (``span``);
* the share of a core each worker got (CPU seconds / wall seconds): below 1
  the machine was busy with other work, which caps the speed-up whatever the
  harness does;
* the harness overhead per job: the time the sweep spends on anything but the
  jobs' own stages (demonstrations, corruption, fit, evaluation), i.e.
  ``(span * workers - sum of stage times) / jobs``, as milliseconds and as a
  share of the mean job time; the pool's one-off start-up is printed apart.

The two runs must give identical rows (apart from clock readings); the script
checks it. Targets: speed-up >= 1.8, overhead < 5 %.

Usage::

    nice -n 10 python benchmarks/sweep_scaling.py [--seeds 4] [--envs gridworld,mountaincar]
"""

from __future__ import annotations

import argparse
import datetime
import io
import multiprocessing
import os
import statistics
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from rich.console import Console

from harness.sweep.executors import LocalExecutor
from harness.sweep.row import TIMING_COLUMNS
from harness.sweep.runner import run_sweep
from harness.sweep.spec import spec_from_mapping
from harness.sweep.store import read_rows

STAGES = ("demos", "corruption", "fit", "evaluate")


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", default="gridworld,mountaincar")
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--eval-episodes", type=int, default=20)
    return parser.parse_args()


def when(stamp: str) -> float:
    return datetime.datetime.fromisoformat(stamp).timestamp()


def _spin(n: int) -> int:
    total = 0
    for i in range(n):
        total += i * i
    return total


def machine_ceiling(repeats: int = 5, n: int = 10_000_000) -> float:
    """Median speed-up of two processes over one on pure CPU work: what the cores allow.

    Shared or throttled virtual cores give less than 2x even for work with no
    communication at all; the sweep's speed-up is judged against this.
    """
    ctx = multiprocessing.get_context("spawn")
    ratios = []
    with ProcessPoolExecutor(2, mp_context=ctx) as pool:
        list(pool.map(_spin, [1000, 1000]))  # start both workers before timing
        for _ in range(repeats):
            start = time.perf_counter()
            list(pool.map(_spin, [n], chunksize=1))
            list(pool.map(_spin, [n], chunksize=1))
            serial = time.perf_counter() - start
            start = time.perf_counter()
            list(pool.map(_spin, [n, n], chunksize=1))
            ratios.append(serial / (time.perf_counter() - start))
    return statistics.median(ratios)


def measure(suite: dict, workers: int, folder: Path) -> dict:
    spec = spec_from_mapping(suite, source="benchmark")
    store = folder / f"workers-{workers}.sqlite"
    start = time.time()
    summary = run_sweep(
        spec,
        store,
        executor=LocalExecutor(workers),
        console=Console(file=io.StringIO()),
        progress=False,
    )
    wall = time.time() - start
    assert summary.failed == 0, [f.error for f in summary.failures]
    rows = read_rows(store)
    first = min(when(r["started_at"]) for r in rows)
    span = max(when(r["finished_at"]) for r in rows) - first
    work = sum(sum(r["timings"].get(s, 0.0) for s in STAGES) for r in rows)
    overhead = (span * workers - work) / len(rows)
    cpu = sum(r["timings"]["cpu"] for r in rows)
    return {
        "workers": workers,
        "jobs": len(rows),
        "wall": wall,
        "span": span,
        "startup": first - start,
        "mean_job": work / len(rows),
        "overhead": overhead,
        # Share of a core each worker got while running jobs: < 1 when other
        # processes compete for the cores, which caps any speed-up.
        "core_share": cpu / (span * workers),
        "rows": {
            r["job_key"]: {k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows
        },
    }


def main() -> None:
    args = parse_args()
    suite = {
        "name": "sweep-scaling",
        "envs": args.envs.split(","),
        "corruptions": ["action-flip", "random"],
        "n_clean": 10,
        "n_corrupted": [0, 2, 4],
        "seeds": list(range(args.seeds)),
        "eval_episodes": args.eval_episodes,
        "learners": ["rment"],
    }
    print(f"load average before: {os.getloadavg()[0]:.2f} (2 cores expected idle)")
    with tempfile.TemporaryDirectory() as folder:
        # Each run in a fresh interpreter, so each starts its own worker pool.
        results = []
        for workers in (1, 2):
            with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
                results.append(pool.submit(measure, suite, workers, Path(folder)).result())
        one, two = results
    print(f"{one['jobs']} RM-ENT jobs ({args.envs}), mean job {one['mean_job'] * 1000:.0f} ms")
    for m in (one, two):
        print(
            f"workers={m['workers']}: wall {m['wall']:.2f} s, span {m['span']:.2f} s, "
            f"pool start-up {m['startup']:.2f} s, overhead/job {m['overhead'] * 1000:.1f} ms "
            f"({100 * m['overhead'] / m['mean_job']:.2f} % of the mean job), "
            f"core share per worker {m['core_share']:.2f}"
        )
    print(
        f"speed-up 2 vs 1 workers: wall {one['wall'] / two['wall']:.2f}x, "
        f"span {one['span'] / two['span']:.2f}x (target >= 1.8x)"
    )
    ceiling = machine_ceiling()
    print(
        f"machine ceiling (pure CPU work, 2 processes vs 1, median of 5): {ceiling:.2f}x; "
        f"sweep span speed-up / ceiling: {one['span'] / two['span'] / ceiling:.2f}"
    )
    print(
        f"harness overhead per job (1 worker): {100 * one['overhead'] / one['mean_job']:.2f} % "
        f"(target < 5 %)"
    )
    same = one["rows"] == two["rows"]
    print(f"rows identical with 1 and 2 workers: {same}")
    if not same:
        for key, row in one["rows"].items():
            other = two["rows"][key]
            columns = [c for c in row if row[c] != other[c]]
            if columns:
                print(
                    f"  {key} {row['env']} {row['corruption']} {row['n_corrupted']} "
                    f"seed {row['seed']}: "
                    + "; ".join(f"{c}: {row[c]!r:.200} vs {other[c]!r:.200}" for c in columns)
                )
        raise SystemExit("rows differ between 1 and 2 workers")


if __name__ == "__main__":
    main()
