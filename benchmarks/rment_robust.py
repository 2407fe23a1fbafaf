"""RM-ENT everywhere (issue 17): clean data, M = "auto" under corruption, and R-PIL's cells.

Three sections, each a grid of (env, corruption, k, seed) cells built as
sweeps build them: ``harness.demos.generate(spec, 10, seed=seed)`` clean
demonstrations, then ``corruption.apply(clean, spec, k, seed=seed)``. The
registered learner ``rment`` is fitted with its defaults (``M = "auto"``)
plus any ``--opt`` and evaluated greedily; normalized return is
``(R - R_random) / (R_expert - R_random)`` with the environment's reference
returns, and detection AUROC scores the weights against the corrupted labels
(:func:`harness.detection.detection_metrics`).

* ``clean``: 10 clean demonstrations on the five discrete tasks.
  Target: normalized IQM >= 0.9 (>= 0.95 on the grid world).
* ``grid``: 10 clean + k corrupted, k in {2, 4, 6, 8} for action-flip,
  random, random-label and structured-adversary, and k in {10, 15} for
  random and random-label. Target per cell (IQM over seeds): normalized
  >= 0.9 and AUROC >= 0.95.
* ``rpil``: the five cells R-PIL publishes (10 expert + 10 bad, mean return
  over 100 episodes; ``/work/shared/peers.md``). R-PIL's "corrupted" (expert
  states, wrong actions) is run as ``random-label``; its "random" as
  ``random`` rollouts.

Seeds: ``--seeds dev`` are the development seeds 100, 101, 102, the only
ones the settings were tuned on; ``--seeds eval`` (the default) are the
evaluation seeds 0-4, not used for tuning.

Usage:
    nice -n 10 python benchmarks/rment_robust.py --out DIR  # everything, eval seeds
    nice -n 10 python benchmarks/rment_robust.py --seeds dev --sections grid --levels 4 8
    python benchmarks/rment_robust.py --summarize DIR      # tables from DIR/rows.jsonl

Writes one JSON line per cell to ``DIR/rows.jsonl`` (resumable: cells
already there are skipped) and the tables to ``DIR/summary.txt``.
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from harness import plugins
from harness.demos import generate
from harness.detection import detection_metrics
from harness.evaluation import evaluate
from harness.leaderboard.stats import iqm

N_CLEAN = 10
ENVS = ("cartpole", "mountaincar", "acrobot", "lunarlander", "gridworld")
CORRUPTIONS = ("action-flip", "random", "random-label", "structured-adversary")
LEVELS = (2, 4, 6, 8)
MAJORITY_LEVELS = (10, 15)  # random and random-label only
SEEDS = {"dev": (100, 101, 102), "eval": (0, 1, 2, 3, 4)}
TARGET_RETURN, TARGET_GRID_RETURN, TARGET_AUROC = 0.9, 0.95, 0.95
#: R-PIL's published mean returns (peers.md): (env, harness corruption) -> (R-PIL, expert).
RPIL = {
    ("mountaincar", "random-label"): (-104.5, -103.9),
    ("acrobot", "random-label"): (-102.7, -80.7),
    ("acrobot", "random"): (-92.9, -80.7),
    ("lunarlander", "random-label"): (195.1, 254.5),
    ("lunarlander", "random"): (226.5, 254.5),
}


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("/tmp/rment/robust"))
    parser.add_argument("--sections", nargs="+", default=["clean", "grid", "rpil"])
    parser.add_argument("--envs", nargs="+", default=list(ENVS))
    parser.add_argument("--corruptions", nargs="+", default=list(CORRUPTIONS))
    parser.add_argument(
        "--levels", nargs="+", type=int, default=None, help="k (2 4 6 8; random kinds add 10 15)"
    )
    parser.add_argument("--seeds", default="eval", help="'dev', 'eval' or a comma list")
    parser.add_argument(
        "--majority-levels",
        nargs="*",
        type=int,
        default=list(MAJORITY_LEVELS),
        help="extra k of random and random-label (10 15)",
    )
    parser.add_argument("--episodes", type=int, default=50, help="episodes (rpil: 100)")
    parser.add_argument("--opt", nargs="*", default=[], help="learner options key=value")
    parser.add_argument("--summarize", type=Path, default=None, help="only print DIR's tables")
    args = parser.parse_args(argv)
    args.seeds = (
        SEEDS[args.seeds] if args.seeds in SEEDS else tuple(int(s) for s in args.seeds.split(","))
    )
    return args


def cells(args: argparse.Namespace) -> list[tuple[str, str, str, int, int]]:
    """Every (section, env, corruption, k, seed) to run, in a deterministic order."""
    out = []
    for seed in args.seeds:
        for env in args.envs:
            if "clean" in args.sections:
                out.append(("clean", env, "none", 0, seed))
            if "grid" in args.sections:
                for corruption in args.corruptions:
                    levels = tuple(args.levels or LEVELS)
                    if corruption in ("random", "random-label"):
                        levels += tuple(args.majority_levels)
                    out += [("grid", env, corruption, k, seed) for k in levels]
            if "rpil" in args.sections:
                out += [
                    ("rpil", env, corruption, N_CLEAN, seed) for (e, corruption) in RPIL if e == env
                ]
    return out


def fit_cell(
    env: str, corruption: str, k: int, seed: int, options: dict[str, str], clean
) -> tuple[Any, np.ndarray]:
    """Fit RM-ENT to the cell's demonstrations; return the fit and the corrupted mask."""
    spec = plugins.get_env(env)
    if k:
        demos = plugins.make_corruption(corruption).apply(clean, spec, k, seed=seed)
        trajectories, bad = list(demos.trajectories), np.asarray(demos.corrupted, dtype=bool)
    else:
        trajectories, bad = list(clean.trajectories), np.zeros(N_CLEAN, dtype=bool)
    result = plugins.make_learner("rment", options).fit(trajectories, spec.task(), seed=seed)
    return result, bad


def decisions(result, bad: np.ndarray) -> dict[str, Any]:
    """What RM-ENT decided: the trusted mass, the feature map, corrupted kept, clean dropped."""
    kept = result.weights > 0
    return {
        "M": result.diagnostics["M"],
        "features": result.diagnostics.get("features"),
        "corrupted_kept": int(np.sum(kept & bad)),
        "clean_dropped": int(np.sum(~kept & ~bad)),
    }


def run_cell(
    section: str, env: str, corruption: str, k: int, seed: int, args, clean
) -> dict[str, Any]:
    spec = plugins.get_env(env)
    options = dict(item.split("=", 1) for item in args.opt)
    result, bad = fit_cell(env, corruption, k, seed, options, clean)
    episodes = 100 if section == "rpil" else args.episodes
    evaluation = evaluate(result.policy, spec, episodes=episodes, seed=seed)
    d = result.diagnostics
    return {
        "section": section,
        "env": env,
        "corruption": corruption,
        "k": k,
        "seed": seed,
        "options": options,
        **decisions(result, bad),
        "auroc": detection_metrics(result.weights, bad).auroc if bad.any() else None,
        "mean_return": evaluation.mean,
        "normalized_return": evaluation.normalized,
        "episodes": episodes,
        "fit_seconds": result.fit_seconds,
        "split_gain": d.get("split_gain"),
        "split_dropped": d.get("split_dropped"),
    }


def _key(row: dict[str, Any]) -> tuple:
    return (row["section"], row["env"], row["corruption"], row["k"], row["seed"])


def summarize(rows: list[dict[str, Any]]) -> str:
    """The tables: one line per cell (IQM over seeds), then R-PIL's cells."""
    lines = []
    groups: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[(row["section"], row["env"], row["corruption"], row["k"])].append(row)
    header = (
        f"{'section':7} {'env':12} {'corruption':21} {'k':>3} {'N':>2} {'norm IQM':>8} "
        f"{'min':>6} {'AUROC IQM':>9} {'bad kept':>8} {'clean drop':>10} {'fit s':>6} verdict"
    )
    lines += [header, "-" * len(header)]
    passed = total = 0
    for key in sorted(g for g in groups if g[0] != "rpil"):
        group = groups[key]
        norm = np.array([r["normalized_return"] for r in group])
        aurocs = [r["auroc"] for r in group if r["auroc"] is not None]
        auroc = iqm(np.array(aurocs)) if aurocs else float("nan")
        goal = TARGET_GRID_RETURN if key[1] == "gridworld" and key[0] == "clean" else TARGET_RETURN
        ok = iqm(norm) >= goal and (not aurocs or auroc >= TARGET_AUROC)
        passed += ok
        total += 1
        lines.append(
            f"{key[0]:7} {key[1]:12} {key[2]:21} {key[3]:3d} {len(group):2d} {iqm(norm):8.3f} "
            f"{norm.min():6.2f} {auroc:9.3f} {sum(r['corrupted_kept'] for r in group):8d} "
            f"{sum(r['clean_dropped'] for r in group):10d} "
            f"{np.median([r['fit_seconds'] for r in group]):6.2f} {'pass' if ok else 'FAIL'}"
        )
    lines.append(f"{passed} of {total} cells meet the target.")
    rpil = sorted(g for g in groups if g[0] == "rpil")
    if rpil:
        lines += [
            "",
            "R-PIL's cells (10 + 10, 100 episodes): mean return over seeds vs published",
            f"{'env':12} {'corruption':13} {'N':>2} {'RM-ENT':>8} {'R-PIL':>7} {'expert':>7}",
        ]
        for key in rpil:
            group = groups[key]
            ours = float(np.mean([r["mean_return"] for r in group]))
            theirs, expert = RPIL[(key[1], key[2])]
            lines.append(
                f"{key[1]:12} {key[2]:13} {len(group):2d} {ours:8.1f} {theirs:7.1f} {expert:7.1f}"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.summarize is not None:
        rows = [json.loads(line) for line in (args.summarize / "rows.jsonl").open()]
        print(summarize(rows))
        return 0
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "rows.jsonl"
    done = {_key(json.loads(line)) for line in path.open()} if path.exists() else set()
    clean_cache: dict[tuple[str, int], Any] = {}
    with path.open("a") as out:
        for section, env, corruption, k, seed in cells(args):
            if (section, env, corruption, k, seed) in done:
                continue
            if (env, seed) not in clean_cache:
                clean_cache[(env, seed)] = generate(plugins.get_env(env), N_CLEAN, seed=seed)
            start = time.perf_counter()
            row = run_cell(section, env, corruption, k, seed, args, clean_cache[(env, seed)])
            row["cell_seconds"] = time.perf_counter() - start
            out.write(json.dumps(row) + "\n")
            out.flush()
            print(
                f"{section} {env} {corruption} k={k} seed={seed}: M={row['M']:.0f} "
                f"norm={row['normalized_return']:.3f} auroc={row['auroc']} "
                f"fit={row['fit_seconds']:.1f}s",
                flush=True,
            )
    rows = [json.loads(line) for line in path.open()]
    text = summarize(rows)
    (args.out / "summary.txt").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    import sys

    raise SystemExit(main(sys.argv[1:]))
