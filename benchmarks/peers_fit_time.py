"""Fit time of R-PIL, ILEED and BCND beside RM-ENT's and BC's, on the same datasets.

For each environment, corruption level and seed, one dataset is made as the
paper suite makes it (``generate(spec, 10, seed=seed)`` plus
``make_corruption(c).apply(clean, spec, k, seed=seed)``), and the five
registered learners (default options) are fit to it one right after the
other, so that all see the same machine load. All fit single-threaded
(``Learner.fit`` sets torch to one thread). The table gives the median fit
time of each learner and its ratio to RM-ENT's and to BC's fit time on the
same datasets (the median of the per-dataset ratios). The default
corruption, ``random``, gives the paper suite's largest datasets (random
rollouts last the full horizon), so the times bound a job's from above.

Usage:
    python benchmarks/peers_fit_time.py           # paper suite's envs, 0 and 15 corrupted
    python benchmarks/peers_fit_time.py --envs gridworld --levels 0 --seeds 0
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from harness import plugins
from harness.demos import generate

PEERS = ("rpil", "ileed", "bcnd")
REFERENCES = ("rment", "bc")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["gridworld", "mountaincar", "acrobot"])
    parser.add_argument("--corruption", default="random", help="random: the longest demos")
    parser.add_argument("--levels", nargs="+", type=int, default=[0, 15])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0])
    parser.add_argument("--n-clean", type=int, default=10)
    parser.add_argument("--out", type=Path, default=None, help="directory for rows and table")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    learners = (*PEERS, *REFERENCES)
    times: dict[tuple[str, int, int], dict[str, float]] = {}
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        rows_file = (args.out / "rows.jsonl").open("w")
    for env in args.envs:
        spec = plugins.get_env(env)
        for level in args.levels:
            for seed in args.seeds:
                data = generate(spec, args.n_clean, seed=seed)
                if level:
                    corruption = plugins.make_corruption(args.corruption)
                    data = corruption.apply(data, spec, level, seed=seed)
                cell = times.setdefault((env, level, seed), {})
                for name in learners:
                    result = plugins.make_learner(name).fit(
                        list(data.trajectories), spec.task(), seed=seed
                    )
                    cell[name] = result.fit_seconds
                    row = {"env": env, "n_corrupted": level, "seed": seed, "learner": name,
                           "n_transitions": data.n_transitions,
                           "fit_seconds": result.fit_seconds}  # fmt: skip
                    print(json.dumps(row), flush=True)
                    if args.out:
                        rows_file.write(json.dumps(row) + "\n")
                        rows_file.flush()

    lines = [
        "Peers' fit time beside RM-ENT's and BC's; command: "
        + " ".join(["python benchmarks/peers_fit_time.py", *(argv or [])]),
        f"{args.n_clean} clean + {args.levels} '{args.corruption}' demonstrations, seeds "
        f"{args.seeds}; default options; median seconds and median per-dataset ratios",
        "",
        f"{'env':12} {'learner':8} {'seconds':>8} {'/ rment':>8} {'/ bc':>8}",
    ]
    lines.append("-" * len(lines[-1]))
    for env in [*args.envs, "all"]:
        cells = [c for (e, _, _), c in times.items() if env in ("all", e)]
        for name in learners:
            seconds = statistics.median(c[name] for c in cells)
            to_rment = statistics.median(c[name] / c["rment"] for c in cells)
            to_bc = statistics.median(c[name] / c["bc"] for c in cells)
            lines.append(f"{env:12} {name:8} {seconds:8.2f} {to_rment:8.2f} {to_bc:8.2f}")
    table = "\n".join(lines)
    print("\n" + table)
    if args.out:
        rows_file.close()
        (args.out / "summary.txt").write_text(table + "\n")
    return 0


if __name__ == "__main__":
    import sys

    raise SystemExit(main(sys.argv[1:]))
