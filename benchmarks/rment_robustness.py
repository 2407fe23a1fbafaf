"""RM-ENT with M = "auto" on 10 clean + k corrupted demonstrations (issue #4).

Each cell generates the clean demonstrations with
``harness.demos.generate(spec, 10, seed=seed)`` and the corrupted ones with
``corruption.apply(clean, spec, k, seed=seed)`` (as sweeps do), fits the
registered learner ``rment`` with its defaults (``M = "auto"``), evaluates the
policy greedily for ``--episodes`` episodes and normalizes the mean return
with the environment's reference returns: (R - R_random) / (R_expert - R_random).

Target of a cell: every corrupted demonstration gets weight 0 and the
normalized return is >= 0.95, for action-flip, random and random-label at
k in {2, 4, 6, 8}, and for random and random-label also at k = 10 (50%).
Action-flip at k = 10 has no target: the flipped demonstrations are as
consistent as the clean ones, and the second table shows what happens there
over several seeds.

Usage:
    python benchmarks/rment_robustness.py            # the full grid, 50 episodes
    python benchmarks/rment_robustness.py --quick    # k in {4, 10}, 10 episodes, 2 flip seeds
    python benchmarks/rment_robustness.py --envs acrobot --levels 8 10 --seeds 0 1

Writes one JSON line per cell to ``--out`` and prints both tables.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from harness import plugins
from harness.demos import generate
from harness.evaluation import evaluate

N_CLEAN = 10
TARGET_RETURN = 0.95


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["mountaincar", "acrobot"])
    parser.add_argument(
        "--corruptions", nargs="+", default=["action-flip", "random", "random-label"]
    )
    parser.add_argument("--levels", nargs="+", type=int, default=None, help="k (2 4 6 8 10)")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0])
    parser.add_argument("--episodes", type=int, default=None, help="evaluation episodes (50)")
    parser.add_argument(
        "--flip-seeds", type=int, default=None, help="seeds of the 50%% action-flip study (5)"
    )
    parser.add_argument("--out", type=Path, default=Path("/tmp/rment/robustness.jsonl"))
    parser.add_argument("--quick", action="store_true", help="k in {4, 10}, 10 episodes")
    args = parser.parse_args(argv)
    args.levels = args.levels or ([4, 10] if args.quick else [2, 4, 6, 8, 10])
    args.episodes = args.episodes or (10 if args.quick else 50)
    args.flip_seeds = args.flip_seeds if args.flip_seeds is not None else (2 if args.quick else 5)
    return args


def has_target(corruption: str, k: int) -> bool:
    return k < N_CLEAN or corruption != "action-flip"


def run_cell(env: str, corruption: str, k: int, seed: int, episodes: int, clean) -> dict[str, Any]:
    spec = plugins.get_env(env)
    demos = plugins.make_corruption(corruption).apply(clean, spec, k, seed=seed)
    result = plugins.make_learner("rment").fit(list(demos.trajectories), spec.task(), seed=seed)
    evaluation = evaluate(result.policy, spec, episodes=episodes, seed=seed)
    kept = result.weights > 0
    bad = demos.corrupted
    return {
        "env": env,
        "corruption": corruption,
        "k": k,
        "seed": seed,
        "M": result.diagnostics["M"],
        "corrupted_kept": int(np.sum(kept & bad)),
        "clean_dropped": int(np.sum(~kept & ~bad)),
        "max_corrupted_weight": float(result.weights[bad].max()) if bad.any() else 0.0,
        "mean_return": evaluation.mean,
        "normalized_return": evaluation.normalized,
        "fit_seconds": result.fit_seconds,
        "kept_group": "clean"
        if not (kept & bad).any()
        else "corrupted"
        if not (kept & ~bad).any()
        else "mixed",
    }


def verdict(row: dict[str, Any]) -> str:
    if not has_target(row["corruption"], row["k"]):
        return "no target"
    ok = row["corrupted_kept"] == 0 and row["normalized_return"] >= TARGET_RETURN
    return "pass" if ok else "FAIL"


def print_grid(rows: list[dict[str, Any]], command: str, episodes: int) -> None:
    print(f"\nRM-ENT, M = auto, {N_CLEAN} clean + k corrupted; command: {command}")
    print(
        f"normalized = (R - R_random) / (R_expert - R_random), greedy, {episodes} episodes; "
        f"target: corrupted weight 0 and normalized >= {TARGET_RETURN}"
    )
    header = (
        f"{'env':12} {'corruption':13} {'k':>3} {'share':>6} {'seed':>4} {'M':>5} "
        f"{'bad kept':>8} {'clean dropped':>13} {'return':>8} {'normalized':>10} "
        f"{'fit s':>6}  verdict"
    )
    print(header)
    print("-" * len(header))
    for r in rows:
        share = r["k"] / (N_CLEAN + r["k"])
        print(
            f"{r['env']:12} {r['corruption']:13} {r['k']:3d} {share:6.0%} {r['seed']:4d} "
            f"{r['M']:5.1f} {r['corrupted_kept']:8d} {r['clean_dropped']:13d} "
            f"{r['mean_return']:8.1f} {r['normalized_return']:10.3f} {r['fit_seconds']:6.2f}  "
            f"{verdict(r)}"
        )
    targeted = [r for r in rows if has_target(r["corruption"], r["k"])]
    passed = sum(verdict(r) == "pass" for r in targeted)
    print(f"{passed} of {len(targeted)} targeted cells pass.")


def print_flip_study(rows: list[dict[str, Any]]) -> None:
    print(f"\n50% action-flip ({N_CLEAN} clean + {N_CLEAN} flipped), by seed:")
    print(f"{'env':12} {'seed':>4} {'M':>5} {'kept group':>10} {'normalized':>10}")
    for r in rows:
        print(
            f"{r['env']:12} {r['seed']:4d} {r['M']:5.1f} {r['kept_group']:>10} "
            f"{r['normalized_return']:10.3f}"
        )


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    command = "python benchmarks/rment_robustness.py " + " ".join(argv or [])
    args.out.parent.mkdir(parents=True, exist_ok=True)
    grid, flips = [], []
    with args.out.open("w") as out:
        for env in args.envs:
            spec = plugins.get_env(env)
            seeds = sorted(set(args.seeds) | set(range(args.flip_seeds)))
            clean = {s: generate(spec, N_CLEAN, seed=s) for s in seeds}
            for corruption in args.corruptions:
                for k in args.levels:
                    for seed in args.seeds:
                        start = time.perf_counter()
                        row = run_cell(env, corruption, k, seed, args.episodes, clean[seed])
                        row["cell_seconds"] = time.perf_counter() - start
                        out.write(json.dumps(row) + "\n")
                        out.flush()
                        grid.append(row)
                        print(f"{env} {corruption} k={k} seed={seed}: {verdict(row)}", flush=True)
            if "action-flip" in args.corruptions:
                for seed in range(args.flip_seeds):
                    known = [
                        r
                        for r in grid
                        if (r["env"], r["corruption"], r["k"], r["seed"])
                        == (env, "action-flip", N_CLEAN, seed)
                    ]
                    flips.append(
                        known[0]
                        if known
                        else run_cell(env, "action-flip", N_CLEAN, seed, args.episodes, clean[seed])
                    )
    print_grid(grid, command.strip(), args.episodes)
    if flips:
        print_flip_study(flips)
    return 0


if __name__ == "__main__":
    import sys

    raise SystemExit(main(sys.argv[1:]))
