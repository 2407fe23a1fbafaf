"""RM-ENT's clean-data return and held-out likelihood per random-Fourier bandwidth (Box tasks).

For each environment whose task map is :class:`harness.features.FourierFeatures`
and each seed: 10 clean demonstrations (``spec.generate(10, seed=seed)``),
plus ``--k`` of ``--corruption`` made as a sweep job makes them; for each
bandwidth, RM-ENT with ``--M`` (default 10) and the task's map at that
bandwidth (the same frequencies, scaled) as its only map, so it also decides
the weights with it, evaluated greedily; and each map's held-out Gaussian
log-likelihood of the clean demonstrations (nats per step, the 2-fold
whole-demonstration comparison ``feature_choice = "auto"`` makes,
:func:`rment_plugin.choice.choose_features`). It shows which bandwidth
imitates in closed loop, whether the held-out likelihood would have picked
it, and what the bandwidth does to the weights.

Use development seeds only (100 and up): the evaluation seeds 0-4 are for
reporting.

Usage:
    python benchmarks/rment_fourier_bandwidth.py --env pendulum --seeds 100 101 102
    python benchmarks/rment_fourier_bandwidth.py --summarize FILE.jsonl

Writes one JSON line per (env, seed, bandwidth) to ``--out`` (appends).
"""

from __future__ import annotations

import argparse
import functools
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from harness import plugins
from harness.evaluation import evaluate
from harness.features import FourierFeatures, LinearFeatures
from rment_plugin.choice import choose_features
from rment_plugin.data import stack_box_demos
from rment_plugin.gaussian import GaussianModel
from rment_plugin.options import RMENTOptions

OUT = Path("benchmarks/results/rment-dev-choices/fourier-bandwidth/rows.jsonl")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="pendulum")
    parser.add_argument("--seeds", nargs="+", type=int, default=[100, 101, 102])
    parser.add_argument("--bandwidths", nargs="+", type=float, default=[0.5, 1.0, 2.0, 4.0])
    parser.add_argument("--M", default="10", help="RM-ENT's M: a count or auto")
    parser.add_argument(
        "--opt", action="append", default=[], metavar="KEY=VALUE", help="an RM-ENT option"
    )
    parser.add_argument("--corruption", default="action-flip")
    parser.add_argument("--k", type=int, default=0, help="corrupted demonstrations added")
    parser.add_argument(
        "--with-linear",
        action="store_true",
        help="also score the linear map held out (heldout_linear): the map the choice weighs",
    )
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--summarize", type=Path, default=None, help="only print a file's table")
    return parser.parse_args(argv)


def heldout_scores(demos, task, maps: dict[str, FourierFeatures], seed: int) -> dict[str, float]:
    """Held-out log-likelihood per map, as RM-ENT's feature choice computes it."""
    options = RMENTOptions()
    space = task.action_space
    model = GaussianModel(
        space.low.ravel(), space.high.ravel(), bounds=options.bounds, floor=options.floor
    )
    stack = functools.partial(stack_box_demos, demos, low=model.low, high=model.high)
    trusted = np.ones(len(demos), dtype=bool)
    _, _, scores = choose_features(
        demos, trusted, maps, stack, options.select_l2, "average", seed=seed, model=model
    )
    return scores


def run(args: argparse.Namespace) -> None:
    """Fit and evaluate every (seed, bandwidth) of ``args``, appending rows to ``args.out``."""
    spec = plugins.get_env(args.env)
    if not isinstance(spec.features, FourierFeatures):
        raise SystemExit(f"{args.env}'s task map is {spec.features!r}, not FourierFeatures.")
    task = spec.task(0)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    for seed in args.seeds:
        clean = spec.generate(10, seed=seed)
        data = clean
        if args.k:
            corruption = plugins.make_corruption(args.corruption, {})
            data = corruption.apply(clean, spec, args.k, seed=seed)
        wrong = np.asarray(data.corrupted, dtype=bool)
        base = spec.features.bandwidth
        maps = {str(b): spec.features.widened(b / base) for b in args.bandwidths}
        candidates = {**maps, "linear": LinearFeatures()} if args.with_linear else maps
        scores = heldout_scores(list(clean.trajectories), task, candidates, seed)
        for name, feature_map in maps.items():
            options = dict(opt.split("=", 1) for opt in args.opt)
            options.update(M=args.M, features=feature_map)
            fit = plugins.make_learner("rment", options).fit(
                list(data.trajectories), task, seed=seed
            )
            result = evaluate(fit.policy, spec, episodes=args.episodes, seed=seed + 1000)
            kept = np.asarray(fit.weights) > 0
            row = {
                "env": args.env,
                "seed": seed,
                "M": args.M,
                "options": ",".join(args.opt),
                "corruption": args.corruption if args.k else "none",
                "k": args.k,
                "bandwidth": float(name),
                "normalized": round(result.normalized, 4),
                "episodes": args.episodes,
                "episodes_below_random": int((result.returns < spec.reference.random).sum()),
                # One map alone is not compared: no score.
                "heldout": round(scores[name], 4) if name in scores else None,
                "heldout_linear": round(scores["linear"], 4) if args.with_linear else None,
                "clean_kept": int((kept & ~wrong).sum()),
                "corrupted_at_0": int((~kept & wrong).sum()),
            }
            with args.out.open("a") as f:
                f.write(json.dumps(row) + "\n")
            print(json.dumps(row), flush=True)


def summarize(path: Path) -> None:
    """Print the markdown table of a rows file, one line per setting and bandwidth."""
    cells: dict[tuple, list[dict]] = defaultdict(list)
    for line in path.read_text().splitlines():
        row = json.loads(line)
        setting = (row["env"], row["M"], row["options"], row["corruption"], row["k"])
        cells[setting, row["bandwidth"]].append(row)
    print(
        "| env | M | options | corruption | k | bandwidth | seeds | mean normalized | min "
        "| episodes below random | best held-out | beats linear held out | clean kept "
        "| corrupted at 0 |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    # The bandwidth whose held-out likelihood is highest, per setting and seed.
    best: dict[tuple, tuple[float, float]] = {}
    for (setting, bandwidth), rows in cells.items():
        for r in rows:
            key = (setting, r["seed"])
            if r["heldout"] is not None and (key not in best or r["heldout"] > best[key][1]):
                best[key] = (bandwidth, r["heldout"])
    for (setting, bandwidth), rows in sorted(cells.items()):
        norm = [r["normalized"] for r in rows]
        wins = sum(best.get((setting, r["seed"]), (None,))[0] == bandwidth for r in rows)
        below = sum(r["episodes_below_random"] for r in rows)
        episodes = sum(r["episodes"] for r in rows)
        clean = sum(r["clean_kept"] for r in rows)
        wrong = sum(r["corrupted_at_0"] for r in rows)
        versus = [r for r in rows if r.get("heldout_linear") is not None]
        beats = sum(r["heldout"] > r["heldout_linear"] for r in versus)
        linear = f"{beats} of {len(versus)} seeds" if versus else "—"
        print(
            f"| {' | '.join(map(str, setting))} | {bandwidth:g} | {len(rows)} "
            f"| {np.mean(norm):.3f} | {min(norm):.2f} | {below} of {episodes} "
            f"| {wins} of {len(rows)} seeds | {linear} | {clean} of {10 * len(rows)} "
            f"| {wrong} of {setting[4] * len(rows)} |"
        )


def main() -> None:
    args = parse_args()
    if args.summarize is not None:
        summarize(args.summarize)
    else:
        run(args)


if __name__ == "__main__":
    main()
