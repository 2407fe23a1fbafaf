"""What RM-ENT's feature choice picks, and what each candidate map would return (issue 17).

For each environment and seed: 10 clean demonstrations
(``harness.demos.generate(spec, 10, seed=seed)``); RM-ENT with its defaults
(``feature_choice = "auto"``) reports the map it chose and the candidates'
held-out log-likelihoods (nats per step, 2 folds, its
``feature_scores`` diagnostics); then RM-ENT is fitted with each map forced
(``feature_choice = "task"`` and ``"linear"``) and evaluated greedily, and
each forced map's held-out greedy accuracy is measured on a fixed 2-fold
split of the demonstrations (fitted with ``M = 5``, all of a fold trusted).
It shows whether held-out likelihood picks the map that imitates better.

Use development seeds only (100 and up): the evaluation seeds 0-4 are for
reporting.

Usage:
    python benchmarks/rment_feature_choice.py --envs mountaincar cartpole --seeds 100 101 102
    python benchmarks/rment_feature_choice.py --summarize FILE.jsonl

Writes one JSON line per (env, seed) to ``--out`` (appends; cells already there are skipped).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from harness import plugins
from harness.demos import generate
from harness.evaluation import evaluate

MAPS = ("task", "linear")
OUT = Path("benchmarks/results/rment-dev-choices/feature-choice.jsonl")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["mountaincar", "cartpole", "acrobot"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[100, 101, 102])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--summarize", type=Path, default=None, help="only print a file's table")
    return parser.parse_args(argv)


def heldout_accuracy(demos, task, choice: str, seed: int) -> float:
    """Share of held-out actions the forced map's greedy policy matches (2 folds)."""
    order = np.random.default_rng(seed).permutation(len(demos))
    folds = (order[: len(demos) // 2], order[len(demos) // 2 :])
    hits = total = 0
    for held, train in (folds, folds[::-1]):
        options = {"M": str(len(train)), "feature_choice": choice}
        policy = (
            plugins.make_learner("rment", options)
            .fit([demos[i] for i in train], task, seed=seed)
            .policy
        )
        for i in held:
            actions, _ = policy.predict(demos[i].obs[:-1], deterministic=True)
            hits += int(np.sum(np.asarray(actions).reshape(-1) == demos[i].acts))
            total += len(demos[i].acts)
    return hits / total


def measure(env: str, seed: int, episodes: int) -> dict:
    spec = plugins.get_env(env)
    task = spec.task()
    demos = list(generate(spec, 10, seed=seed).trajectories)
    chosen = plugins.make_learner("rment").fit(demos, task, seed=seed).diagnostics
    row = {
        "env": env,
        "seed": seed,
        "chosen": chosen["features"],
        "scores": chosen["feature_scores"],
    }
    for choice in MAPS:
        fit = plugins.make_learner("rment", {"feature_choice": choice}).fit(demos, task, seed=seed)
        row[choice] = {
            "normalized": evaluate(fit.policy, spec, episodes=episodes, seed=seed).normalized,
            "heldout_accuracy": heldout_accuracy(demos, task, choice, seed),
        }
    return row


def summarize(rows: list[dict]) -> str:
    lines = [
        f"{'env':12} {'seed':>4} {'chosen':7} {'LL lin-task':>11} "
        f"{'norm task':>9} {'norm lin':>8} {'acc task':>8} {'acc lin':>7}"
    ]
    for r in rows:
        margin = r["scores"]["linear"] - r["scores"]["task"]
        lines.append(
            f"{r['env']:12} {r['seed']:4d} {r['chosen']:7} {margin:11.3f} "
            f"{r['task']['normalized']:9.3f} {r['linear']['normalized']:8.3f} "
            f"{r['task']['heldout_accuracy']:8.3f} {r['linear']['heldout_accuracy']:7.3f}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    if args.summarize is not None:
        print(summarize([json.loads(line) for line in args.summarize.read_text().splitlines()]))
        return
    args.out.parent.mkdir(parents=True, exist_ok=True)
    done = set()
    if args.out.exists():
        done = {(r["env"], r["seed"]) for r in map(json.loads, args.out.read_text().splitlines())}
    for env in args.envs:
        for seed in args.seeds:
            if (env, seed) in done:
                continue
            row = measure(env, seed, args.episodes)
            with args.out.open("a") as handle:
                handle.write(json.dumps(row) + "\n")
            print(summarize([row]).splitlines()[1], flush=True)


if __name__ == "__main__":
    main()
