"""R-PIL reproduction: 10 expert + 10 corrupted demonstrations, beside its published numbers.

For each case of R-PIL's paper (MountainCar with expert states and wrong
actions, here ``action-flip``; Acrobot and LunarLander with ``random-label``
and ``random``) and each seed, the datasets are
``generate(spec, 10, seed=seed)`` plus ``make_corruption(c).apply(clean, spec,
10, seed=seed)``. The registered ``rpil`` (default options) and ``rment``
(default options, ``M = "auto"``) are fit to the same data one after the
other and evaluated greedily for ``--episodes`` episodes from ``seed``.

The table gives the mean over seeds of each seed's mean return, the
published R-PIL number and the published plain logistic regression's (both
from ``../shared/peers.md``), and ``|ours - published| / (R_expert -
R_random)`` with this harness's reference returns; ``*`` marks gaps over 10%.
A second MountainCar row (``random-label``) compares the same published
number with wrong actions drawn at random rather than by a fixed permutation.

Usage:
    python benchmarks/peers_rpil.py                       # 5 seeds, 100 episodes
    python benchmarks/peers_rpil.py --seeds 0 --episodes 10
    python benchmarks/peers_rpil.py --out benchmarks/results/peers-rpil
    python benchmarks/peers_rpil.py --clean-only --out benchmarks/results/peers-rpil
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from harness import plugins
from harness.demos import generate
from harness.detection import detection_metrics
from harness.evaluation import evaluate

#: (env, corruption, published R-PIL, published logistic regression, published expert).
CASES = (
    ("mountaincar", "action-flip", -104.5, -132.0, -103.9),
    # Not in the brief: R-PIL's "corrupted" MountainCar data with the wrong
    # actions drawn at random instead of by a fixed permutation (see README).
    ("mountaincar", "random-label", -104.5, -132.0, -103.9),
    ("acrobot", "random-label", -102.7, -102.1, -80.7),
    ("acrobot", "random", -92.9, -397.7, -80.7),
    ("lunarlander", "random-label", 195.1, -22.2, 254.5),
    ("lunarlander", "random", 226.5, -342.6, 254.5),
)
LEARNERS = ("rpil", "rment")
GAP = 0.10


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--n", type=int, default=10, help="expert and corrupted demos each")
    parser.add_argument("--out", type=Path, default=None, help="directory for rows and table")
    parser.add_argument(
        "--clean-only",
        action="store_true",
        help="fit rpil to the expert demonstrations alone (plain logistic regression)",
    )
    return parser.parse_args(argv)


def clean_only(args: argparse.Namespace, argv: list[str] | None) -> int:
    """R-PIL on the expert demonstrations alone: the ceiling of its policy class."""
    lines = [
        "R-PIL on the 10 expert demonstrations alone; command: "
        + " ".join(["python benchmarks/peers_rpil.py", *(argv or [])]),
        f"mean over seeds {args.seeds} of the mean greedy return over {args.episodes} episodes",
        "",
        f"{'env':12} {'rpil clean':>10} {'sd':>6} {'expert':>8}",
    ]
    for env in dict.fromkeys(case[0] for case in CASES):
        spec = plugins.get_env(env)
        returns = []
        for seed in args.seeds:
            clean = generate(spec, args.n, seed=seed)
            result = plugins.make_learner("rpil").fit(
                list(clean.trajectories), spec.task(), seed=seed
            )
            returns.append(evaluate(result.policy, spec, episodes=args.episodes, seed=seed).mean)
            print(json.dumps({"env": env, "seed": seed, "mean_return": returns[-1]}), flush=True)
        sd = statistics.stdev(returns) if len(returns) > 1 else 0.0
        lines.append(
            f"{env:12} {statistics.mean(returns):10.1f} {sd:6.1f} {spec.reference.expert:8.1f}"
        )
    table = "\n".join(lines)
    print("\n" + table)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "clean-only.txt").write_text(table + "\n")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.clean_only:
        return clean_only(args, argv)
    rows = []
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        rows_file = (args.out / "rows.jsonl").open("w")
    for env, corruption, *_ in CASES:
        spec = plugins.get_env(env)
        for seed in args.seeds:
            clean = generate(spec, args.n, seed=seed)
            data = plugins.make_corruption(corruption).apply(clean, spec, args.n, seed=seed)
            for name in LEARNERS:
                result = plugins.make_learner(name).fit(
                    list(data.trajectories), spec.task(), seed=seed
                )
                evaluation = evaluate(result.policy, spec, episodes=args.episodes, seed=seed)
                auroc = detection_metrics(result.weights, data.corrupted).auroc
                row = {
                    "env": env,
                    "corruption": corruption,
                    "seed": seed,
                    "learner": name,
                    "mean_return": evaluation.mean,
                    "normalized": evaluation.normalized,
                    "fit_seconds": result.fit_seconds,
                    "auroc": auroc,
                }
                rows.append(row)
                print(json.dumps(row), flush=True)
                if args.out:
                    rows_file.write(json.dumps(row) + "\n")
                    rows_file.flush()

    lines = [
        "R-PIL reproduction: 10 expert + 10 corrupted demonstrations; command: "
        + " ".join(["python benchmarks/peers_rpil.py", *(argv or [])]),
        f"mean over seeds {args.seeds} of the mean greedy return over {args.episodes} episodes;",
        "published numbers: R-PIL's paper (plain logistic regression in 'pub LR');",
        "gap = |ours - published R-PIL| / (R_expert - R_random), harness references; * > 10%",
        "",
        f"{'env':12} {'corruption':13} {'pub R-PIL':>9} {'pub LR':>8} {'pub exp':>8} "
        f"{'rpil':>8} {'sd':>6} {'rment':>8} {'sd':>6} {'gap':>6} {'rpil AUROC':>10} "
        f"{'rment AUROC':>11}",
    ]
    lines.append("-" * len(lines[-1]))
    for env, corruption, published, published_lr, published_expert in CASES:
        reference = plugins.get_env(env).reference

        def pick(name: str, key: str, env: str = env, corruption: str = corruption) -> list:
            return [
                r[key]
                for r in rows
                if r["env"] == env and r["corruption"] == corruption and r["learner"] == name
            ]

        ours, rment = pick("rpil", "mean_return"), pick("rment", "mean_return")
        sd = statistics.stdev(ours) if len(ours) > 1 else 0.0
        sd_rment = statistics.stdev(rment) if len(rment) > 1 else 0.0
        gap = abs(statistics.mean(ours) - published) / (reference.expert - reference.random)
        lines.append(
            f"{env:12} {corruption:13} {published:9.1f} {published_lr:8.1f} "
            f"{published_expert:8.1f} {statistics.mean(ours):8.1f} {sd:6.1f} "
            f"{statistics.mean(rment):8.1f} {sd_rment:6.1f} {gap:5.0%}{'*' if gap > GAP else ' '} "
            f"{statistics.mean(pick('rpil', 'auroc')):10.2f} "
            f"{statistics.mean(pick('rment', 'auroc')):11.2f}"
        )
    table = "\n".join(lines)
    print("\n" + table)
    if args.out:
        rows_file.close()
        (args.out / "summary.txt").write_text(table + "\n")
    return 0


if __name__ == "__main__":
    import sys

    raise SystemExit(main(sys.argv[1:]))
