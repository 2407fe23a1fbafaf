"""Returns of the baselines BC, FEM and GTAL on clean demonstrations (issues #5 and #19).

Each job fits one learner to ``--demos`` clean expert demonstrations
(``harness.demos.generate(spec, n, seed=seed)``, as sweeps do), evaluates the
policy greedily for ``--episodes`` episodes and normalizes the mean return with
the environment's reference returns: (R - R_random) / (R_expert - R_random).
FEM and GTAL also report their learning curve: the normalized true return of
their training episodes against environment steps, the steps at which it
first reaches ``--threshold``, and its steps to plateau (:func:`steps_to_plateau`).

Targets: BC >= 0.95 in the grid world and >= 0.9 on cartpole, mountaincar and
acrobot; FEM and GTAL >= 0.8 on cartpole and acrobot within 1.5 M environment
steps (mountaincar as measured). The seeds 0-4 are evaluation seeds: BC's
rule was chosen on seeds 100-102 (``benchmarks/results/bc-selection-dev/``).

Usage:
    python benchmarks/baselines_returns.py                 # 5 seeds, 1.5 M steps
    python benchmarks/baselines_returns.py --quick         # 1 seed, 100 k steps
    python benchmarks/baselines_returns.py --learners bc   # BC on all four envs
    python benchmarks/baselines_returns.py --learners fem gtal --envs acrobot \\
        --seeds 0 1 --env-steps 500000 --jobs 2 --opt fem.inner_loop=ppo

Outputs in ``--out``: ``results.jsonl`` (one line per finished job; a rerun
skips the jobs already there), ``summary.csv``, ``curves.csv`` and
``curves.png``.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from harness import plugins
from harness.demos import generate
from harness.evaluation import evaluate
from harness.options import options_as_dict, parse_assignments

INTERACTIVE = ("fem", "gtal")
TARGETS = {"bc": 0.9, "fem": 0.8, "gtal": 0.8}
#: Targets that differ from TARGETS in one environment.
ENV_TARGETS = {("bc", "gridworld"): 0.95}


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--envs", nargs="+", default=["gridworld", "cartpole", "mountaincar", "acrobot"]
    )
    parser.add_argument("--learners", nargs="+", default=["bc", "fem", "gtal"])
    parser.add_argument("--seeds", nargs="+", type=int, default=None, help="default 0..4")
    parser.add_argument("--demos", type=int, default=10, help="clean demonstrations per job")
    parser.add_argument("--env-steps", type=int, default=None, help="FEM/GTAL budget (1.5 M)")
    parser.add_argument("--episodes", type=int, default=None, help="evaluation episodes (50)")
    parser.add_argument("--threshold", type=float, default=0.8, help="curve level to reach")
    parser.add_argument(
        "--plateau-margin", type=float, default=0.05, help="plateau: within this of the end"
    )
    parser.add_argument(
        "--opt", action="append", default=[], metavar="LEARNER.KEY=VALUE", help="learner option"
    )
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (1 per core)")
    parser.add_argument("--out", type=Path, default=Path("/tmp/baselines/returns"))
    parser.add_argument("--quick", action="store_true", help="1 seed, 100 k steps, 10 episodes")
    args = parser.parse_args(argv)
    quick = args.quick
    args.seeds = args.seeds if args.seeds is not None else ([0] if quick else list(range(5)))
    args.env_steps = args.env_steps or (100_000 if quick else 1_500_000)
    args.episodes = args.episodes or (10 if quick else 50)
    return args


def learner_options(assignments: list[str]) -> dict[str, dict[str, str]]:
    options: dict[str, dict[str, str]] = {}
    for key, value in parse_assignments(assignments).items():
        learner, sep, name = key.partition(".")
        if not sep:
            raise SystemExit(f"--opt {key}={value}: expected LEARNER.KEY=VALUE.")
        options.setdefault(learner, {})[name] = value
    return options


def job_key(job: dict[str, Any]) -> str:
    return json.dumps(job, sort_keys=True)


def run_job(job: dict[str, Any]) -> dict[str, Any]:
    """Fit and evaluate one job; returns raw returns (normalized later, see normalize_rows)."""
    spec = plugins.get_env(job["env"])
    demos = generate(spec, job["demos"], seed=job["seed"])
    learner = plugins.make_learner(job["learner"], job["options"])
    task = spec.task(env_step_budget=job["env_steps"] if job["learner"] in INTERACTIVE else 0)
    result = learner.fit(demos.trajectories, task, seed=job["seed"])
    evaluation = evaluate(result.policy, spec, episodes=job["episodes"], seed=job["seed"])
    curve = result.diagnostics.get("curve", {"env_steps": [], "mean_return": []})
    return {
        "key": job_key(job),
        **job,
        "resolved_options": options_as_dict(learner.options),
        "inner_loop": result.diagnostics.get("inner_loop"),
        "mean_return": evaluation.mean,
        "episode_returns": evaluation.returns.tolist(),
        "env_steps_used": result.env_steps,
        "fit_seconds": result.fit_seconds,
        "curve_env_steps": curve["env_steps"],
        "curve_return": curve["mean_return"],
        "learning_curve": result.diagnostics.get("learning_curve"),
        "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }


def steps_to_plateau(
    steps: list[int], values: list[float | None], margin: float, window: int = 3
) -> int | None:
    """Return the first checkpoint from which the curve stays within ``margin`` of its end level.

    The curve is smoothed by a trailing mean over ``window`` checkpoints; its
    end level is the last smoothed value (``curve_end`` in the summary: a
    curve that plateaus at its first point has learned nothing). ``None``
    when the curve has fewer than ``window`` points or a missing one.
    """
    smoothed = _smoothed(values, window)
    if smoothed is None:
        return None
    away = np.flatnonzero(np.abs(smoothed - smoothed[-1]) > margin)
    first = 0 if len(away) == 0 else int(away[-1]) + 1
    return int(steps[first + window - 1])


def _smoothed(values: list[float | None], window: int = 3) -> np.ndarray | None:
    """Trailing mean of ``values`` over ``window`` points (``len - window + 1`` of them).

    ``None`` when there are fewer than ``window`` values or one is missing.
    """
    if len(values) < window or any(v is None for v in values):
        return None
    return np.convolve(np.asarray(values, dtype=float), np.ones(window) / window, mode="valid")


def normalize_rows(
    rows: list[dict[str, Any]], threshold: float, margin: float
) -> list[dict[str, Any]]:
    """Add normalized returns, curves, the steps to ``threshold`` and to plateau."""
    out = []
    for row in rows:
        reference = plugins.get_env(row["env"]).reference
        if reference is None:
            raise SystemExit(
                f"Environment '{row['env']}' has no reference returns yet (references.json); "
                "the raw results are kept in results.jsonl: rerun once they exist."
            )
        curve = [None if r is None else reference.normalize(r) for r in row["curve_return"]]
        reached = [
            s
            for s, n in zip(row["curve_env_steps"], curve, strict=True)
            if n is not None and n >= threshold
        ]
        out.append(
            {
                **row,
                "normalized_return": reference.normalize(row["mean_return"]),
                "curve_normalized": curve,
                "steps_to_threshold": reached[0] if reached else None,
                "steps_to_plateau": steps_to_plateau(row["curve_env_steps"], curve, margin),
                "curve_end": None
                if (smoothed := _smoothed(curve)) is None
                else float(smoothed[-1]),
            }
        )
    return out


def load_done(path: Path) -> dict[str, dict[str, Any]]:
    if not path.exists():
        return {}
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return {row["key"]: row for row in rows}


def summarize(rows: list[dict[str, Any]], out: Path, threshold: float) -> list[dict[str, Any]]:
    summary = []
    for env in sorted({r["env"] for r in rows}):
        for learner in sorted({r["learner"] for r in rows if r["env"] == env}):
            group = [r for r in rows if r["env"] == env and r["learner"] == learner]
            norm = np.array([r["normalized_return"] for r in group])
            reached = [r["steps_to_threshold"] for r in group if r["steps_to_threshold"]]
            plateaus = [r["steps_to_plateau"] for r in group if r["steps_to_plateau"]]
            summary.append(
                {
                    "env": env,
                    "learner": learner,
                    "inner_loop": group[0]["inner_loop"] or "",
                    "n_seeds": len(group),
                    "normalized_mean": round(float(norm.mean()), 3),
                    "normalized_std": round(float(norm.std()), 3),
                    "normalized_min": round(float(norm.min()), 3),
                    "return_mean": round(float(np.mean([r["mean_return"] for r in group])), 2),
                    "target": ENV_TARGETS.get((learner, env), TARGETS.get(learner, "")),
                    "env_steps": int(np.mean([r["env_steps_used"] for r in group])),
                    f"reached_{threshold}": (
                        f"{len(reached)}/{len(group)}" if learner in INTERACTIVE else ""
                    ),
                    "median_steps_to_threshold": int(np.median(reached)) if reached else "",
                    "steps_to_plateau": "/".join(str(p) for p in plateaus),
                    "curve_end": "/".join(
                        f"{r['curve_end']:.2f}" for r in group if r["curve_end"] is not None
                    ),
                    "fit_seconds_mean": round(float(np.mean([r["fit_seconds"] for r in group])), 1),
                }
            )
    with open(out / "summary.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(summary[0]))
        writer.writeheader()
        writer.writerows(summary)
    with open(out / "curves.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["env", "learner", "seed", "env_steps", "mean_return", "normalized"])
        for r in sorted(rows, key=lambda r: (r["env"], r["learner"], r["seed"])):
            for s, ret, n in zip(
                r["curve_env_steps"], r["curve_return"], r["curve_normalized"], strict=True
            ):
                writer.writerow([r["env"], r["learner"], r["seed"], s, ret, n])
    return summary


def plot(rows: list[dict[str, Any]], out: Path, threshold: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import EngFormatter

    envs = sorted({r["env"] for r in rows})
    fig, axes = plt.subplots(1, len(envs), figsize=(5 * len(envs), 3.8), squeeze=False)
    colors = {"bc": "tab:gray", "fem": "tab:blue", "gtal": "tab:orange"}
    for ax, env in zip(axes[0], envs, strict=True):
        for learner in sorted({r["learner"] for r in rows if r["env"] == env}):
            group = [r for r in rows if r["env"] == env and r["learner"] == learner]
            color = colors.get(learner)
            if learner not in INTERACTIVE:
                level = np.mean([r["normalized_return"] for r in group])
                ax.axhline(level, color=color, ls=":", label=f"{learner} (greedy, 0 steps)")
                continue
            curves = [
                np.array([np.nan if v is None else v for v in r["curve_normalized"]]) for r in group
            ]
            for i, (r, norm) in enumerate(zip(group, curves, strict=True)):
                ax.plot(
                    r["curve_env_steps"],
                    norm,
                    color=color,
                    alpha=0.8 if len(group) == 1 else 0.3,
                    lw=1,
                    label=f"{learner}, training episodes (n={len(group)})" if i == 0 else None,
                )
            same_grid = all(r["curve_env_steps"] == group[0]["curve_env_steps"] for r in group)
            if len(group) > 1 and same_grid:
                mean = np.nanmean(np.stack(curves), axis=0)
                ax.plot(group[0]["curve_env_steps"], mean, color=color, lw=2, label="mean")
            finals = [r["normalized_return"] for r in group]
            ax.scatter(
                [group[0]["env_steps_used"]] * len(finals),
                finals,
                color=color,
                marker="x",
                zorder=3,
                label=f"{learner} final greedy",
            )
        ax.axhline(threshold, color="k", lw=0.6, ls="--")
        ax.set_title(env)
        ax.xaxis.set_major_formatter(EngFormatter())
        ax.set_xlabel("environment steps")
        ax.set_ylabel("normalized return")
        ax.set_ylim(-0.2, 1.2)
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(out / "curves.png", dpi=120)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    options = learner_options(args.opt)
    jobs = [
        {
            "env": env,
            "learner": learner,
            "seed": seed,
            "demos": args.demos,
            "episodes": args.episodes,
            "env_steps": args.env_steps if learner in INTERACTIVE else 0,
            "options": options.get(learner, {}),
        }
        for env in args.envs
        for learner in args.learners
        for seed in args.seeds
    ]
    results_path = args.out / "results.jsonl"
    done = load_done(results_path)
    todo = [job for job in jobs if job_key(job) not in done]
    print(f"{len(jobs)} jobs, {len(jobs) - len(todo)} already in {results_path}.", flush=True)
    with open(results_path, "a") as log, ProcessPoolExecutor(args.jobs) as pool:
        for row in pool.map(run_job, todo):
            log.write(json.dumps(row) + "\n")
            log.flush()
            done[row["key"]] = row
            print(
                f"{row['env']:12s} {row['learner']:5s} seed {row['seed']}: "
                f"return {row['mean_return']:.1f}, {row['env_steps_used']} steps, "
                f"{row['fit_seconds']:.0f} s",
                flush=True,
            )
    rows = normalize_rows([done[job_key(job)] for job in jobs], args.threshold, args.plateau_margin)
    summary = summarize(rows, args.out, args.threshold)
    plot(rows, args.out, args.threshold)
    command = " ".join(sys.argv[1:] if argv is None else argv)
    print(f"\nCommand: python benchmarks/baselines_returns.py {command}".rstrip())
    print(
        "Normalized return = (R - R_random) / (R_expert - R_random), greedy, "
        f"{args.episodes} episodes, {args.demos} clean demonstrations."
    )
    columns = list(summary[0])
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for row in summary:
        print("| " + " | ".join(str(row[c]) for c in columns) + " |")
    print(f"\nWrote {args.out / 'summary.csv'}, curves.csv, curves.png.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
