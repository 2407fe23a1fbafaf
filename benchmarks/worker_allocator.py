"""A sweep job's CPU time with and without the worker's allocator settings, side by side.

:func:`harness.sweep.worker.run_job` applies
:data:`harness.sweep.worker.MALLOC_SETTINGS` (glibc ``mallopt``) before each
job. This script runs one suite job twice at the same time, in two fresh
processes: one as a sweep worker runs it, one with the settings skipped
(glibc's defaults). It prints each run's user and system CPU seconds, minor
page faults and peak memory, the ratio of their CPU times, and whether the
two rows' returns are identical (they must be: the settings change where
memory comes from, not what is computed).

Usage:
    python benchmarks/worker_allocator.py    # robust suite: seals-mountaincar FEM, clean, seed 0
    python benchmarks/worker_allocator.py --label bc --env seals-acrobot \
        --corruption action-flip --level 4
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

#: Runs in each child: the job, then its resource usage and returns as one JSON line.
CHILD = """
import json, resource, sys
from harness.sweep import worker
from harness.sweep.suites import load_suite
args = json.loads(sys.argv[1])
if not args["tuned"]:
    worker.keep_freed_memory = lambda: None
wanted = (args["env"], args["label"], args["seed"], args["level"])
job = next(
    j for j in load_suite(args["suite"]).jobs()
    if (j.env, j.label, j.seed, j.n_corrupted) == wanted
    and (args["level"] == 0 or j.corruption == args["corruption"])
)
before = resource.getrusage(resource.RUSAGE_SELF)
row = worker.run_job(job)
after = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({
    "job": job.describe(),
    "status": row["status"],
    "user": after.ru_utime - before.ru_utime,
    "system": after.ru_stime - before.ru_stime,
    "faults": after.ru_minflt - before.ru_minflt,
    "peak_mb": after.ru_maxrss / 1024,
    "returns": row.get("episode_returns"),
}))
"""


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="robust")
    parser.add_argument("--env", default="seals-mountaincar")
    parser.add_argument("--label", default="fem")
    parser.add_argument("--corruption", default="none")
    parser.add_argument("--level", type=int, default=0, help="corrupted demonstrations")
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    children = {}
    for tuned in (True, False):
        spec = dict(vars(args), tuned=tuned)
        children[tuned] = subprocess.Popen(
            [sys.executable, "-c", CHILD, json.dumps(spec)], stdout=subprocess.PIPE, text=True
        )
    runs = {}
    for tuned, child in children.items():
        out, _ = child.communicate()
        if child.returncode:
            print(f"the {'tuned' if tuned else 'default'} run failed", file=sys.stderr)
            return 1
        runs[tuned] = json.loads(out.strip().splitlines()[-1])

    command = "python benchmarks/worker_allocator.py " + " ".join(argv or [])
    print(f"{runs[True]['job']}; command: {command.strip()}")
    header = (
        f"{'allocator':22} {'user s':>8} {'system s':>9} {'CPU s':>8} {'faults':>10} {'peak MB':>8}"
    )
    print(header)
    print("-" * len(header))
    for tuned, name in ((False, "glibc defaults"), (True, "MALLOC_SETTINGS")):
        run = runs[tuned]
        print(
            f"{name:22} {run['user']:8.1f} {run['system']:9.1f} {run['user'] + run['system']:8.1f} "
            f"{run['faults']:10d} {run['peak_mb']:8.0f}"
        )
    cpu = {tuned: run["user"] + run["system"] for tuned, run in runs.items()}
    same = runs[True]["returns"] == runs[False]["returns"]
    print(
        f"CPU time, defaults / settings: {cpu[False] / cpu[True]:.2f}x; returns identical: {same}"
    )
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
