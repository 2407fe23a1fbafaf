"""``harness expert``: train the RL experts, check them against their bars, measure references.

* ``harness expert train ENV`` trains the expert of ``ENV`` by its recipe
  (:data:`harness.envs.expert_training.RECIPES`) and writes ``ENV.zip`` and
  ``ENV.json`` into the package's expert folder (or ``--out DIR``).
* ``harness expert check`` evaluates every expert from its stored files,
  greedily over 100 episodes, and exits 1 if one falls below its bar.
* ``harness expert references`` measures the random and expert returns and
  merges them into the ``references.json`` of each environment's
  ``reference_package`` (``harness/envs/references.json`` for the built-ins; a
  plugin's own package for its environments), or into ``--out FILE``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

HELP = "Train the RL experts, check them against their bars, or measure reference returns."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the actions of ``harness expert`` and their options."""
    from harness.envs.expert_training import RECIPES, UNFINISHED
    from harness.envs.experts import BARS

    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    train = actions.add_parser(
        "train", help="train one expert by its recorded recipe (seeded; minutes on one core)"
    )
    train.add_argument(
        "env", choices=sorted({**RECIPES, **UNFINISHED}), help="environment to train the expert of"
    )
    train.add_argument(
        "--out",
        type=Path,
        default=None,
        help="folder to write ENV.zip and ENV.json to (default: the package's expert folder)",
    )
    train.add_argument("--seed", type=int, default=None, help="override the recipe's seed")
    train.add_argument("--verbose", action="store_true", help="log every training update")
    train.add_argument(
        "--checkpoint",
        type=Path,
        default=None,
        help=(
            "folder of a resumable run (off-policy and ARS recipes): resume from it, save to it; "
            "its agent is loaded by stable-baselines3, which unpickles, so only resume a folder "
            "you wrote"
        ),
    )
    train.add_argument(
        "--checkpoint-every",
        type=int,
        default=25_000,
        help="with --checkpoint: steps between checkpoints (default 25000)",
    )
    train.add_argument(
        "--stop-at",
        type=int,
        default=None,
        help="with --checkpoint: stop and checkpoint once this many steps are done",
    )

    check = actions.add_parser(
        "check",
        help="evaluate every trained expert greedily and fail if one is below its bar "
        "(the fixed-horizon twins, which load their twin's expert, only with --env)",
    )
    check.add_argument(
        "--env", action="append", choices=sorted(BARS), help="check only this env (repeatable)"
    )
    check.add_argument("--episodes", type=int, default=100, help="episodes per expert")
    check.add_argument("--seed", type=int, default=0, help="seed of the environment resets")
    check.add_argument(
        "--workers",
        type=int,
        default=min(2, os.cpu_count() or 1),
        help="experts evaluated side by side, one process each (default: up to 2)",
    )

    refs = actions.add_parser(
        "references", help="measure random and expert returns and store them as package data"
    )
    refs.add_argument(
        "--env", action="append", help="measure only this env (repeatable; default: built-ins)"
    )
    refs.add_argument("--episodes", type=int, default=100, help="episodes per policy")
    refs.add_argument("--seed", type=int, default=0, help="seed of the measurement")
    refs.add_argument(
        "--out",
        type=Path,
        default=None,
        help="merge into this file (default: references.json of each env's reference_package)",
    )


def _train(args: argparse.Namespace) -> int:
    import dataclasses

    from harness import plugins
    from harness.envs import expert_training, experts

    recipe = expert_training.recipe_of(args.env)
    if args.seed is not None:
        recipe = dataclasses.replace(recipe, seed=args.seed)
    record = expert_training.train(
        plugins.get_env(args.env),
        recipe,
        folder=args.out,
        verbose=int(args.verbose),
        checkpoint=args.checkpoint,
        checkpoint_every=args.checkpoint_every,
        stop_at=args.stop_at,
    )
    if record is None:
        print(
            f"{args.env}: stopped at {args.stop_at} of {recipe.n_timesteps} steps; "
            f"resume with --checkpoint {args.checkpoint}"
        )
        return 0
    zip_path, _ = experts.expert_paths(args.env, args.out)
    ev = record["evaluation"]
    print(
        f"{args.env}: trained {recipe.algo} for {recipe.n_timesteps} steps in "
        f"{record['train_seconds']:.0f} s -> {zip_path}\n"
        f"  greedy {ev['greedy_mean']:.1f} ± {ev['greedy_std']:.1f}, "
        f"sampled {ev['sampled_mean']:.1f} ± {ev['sampled_std']:.1f} "
        f"over {ev['episodes']} episodes (bar {experts.BARS.get(args.env, 'none')})"
    )
    return 0


def _greedy_returns(name: str, episodes: int, seed: int) -> tuple[float, float]:
    """Return the mean and deviation of ``name``'s greedy expert over ``episodes`` episodes."""
    from harness import plugins
    from harness.evaluation import evaluate

    spec = plugins.get_env(name)
    returns = evaluate(spec.load_expert(seed), spec, episodes=episodes, seed=seed).returns
    return float(returns.mean()), float(returns.std())


def _check(args: argparse.Namespace) -> int:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from rich.console import Console
    from rich.table import Table

    from harness.envs.experts import BARS, SHARED_EXPERTS

    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}.")
    table = Table(title=f"experts, greedy, {args.episodes} episodes", title_justify="left")
    for column in ("env", "mean", "std", "bar", "result"):
        table.add_column(column)
    failed = []
    # A twin's expert is its twin's model file, checked under the twin's name; its
    # returns on the fixed-horizon task equal the twin's (tests/tasks/test_fixed_horizon.py).
    names = args.env or sorted(set(BARS) - set(SHARED_EXPERTS))
    episodes, seeds = [args.episodes] * len(names), [args.seed] * len(names)
    workers = min(args.workers, len(names))
    if workers == 1:
        results = list(map(_greedy_returns, names, episodes, seeds))
    else:
        # Each evaluation is seeded on its own, so running them side by side changes no number.
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            results = list(pool.map(_greedy_returns, names, episodes, seeds))
    for name, (mean, std) in zip(names, results, strict=True):
        ok = mean >= BARS[name]
        if not ok:
            failed.append(name)
        table.add_row(
            name,
            f"{mean:.2f}",
            f"{std:.2f}",
            f"{BARS[name]:g}",
            "[green]pass[/green]" if ok else "[red]FAIL[/red]",
        )
    Console().print(table)
    if failed:
        print(f"below the bar: {', '.join(failed)}", file=sys.stderr)
    return int(bool(failed))


def _references(args: argparse.Namespace) -> int:
    from harness import plugins
    from harness.envs import catalog, references
    from harness.registry import RegistryError

    names = args.env or [spec.name for spec in catalog.BUILTIN]
    try:
        specs = [plugins.get_env(name) for name in names]
        paths = [args.out or references.references_path(spec) for spec in specs]
    except (RegistryError, ValueError) as exc:
        print(f"harness expert references: error: {exc}", file=sys.stderr)
        return 2
    by_path: dict[Path, dict] = {}
    for spec, path in zip(specs, paths, strict=True):
        ref = references.measure(spec, episodes=args.episodes, seed=args.seed)
        by_path.setdefault(path, {})[spec.name] = ref
        print(
            f"{spec.name}: random {ref.random:.2f} ± {ref.random_std:.2f}, "
            f"expert {ref.expert:.2f} ± {ref.expert_std:.2f}"
        )
    for path, entries in by_path.items():
        print(f"wrote {', '.join(entries)} to {references.write(entries, path)}")
    return 0


def run(args: argparse.Namespace) -> int:
    """Run the chosen action; returns the exit code."""
    return {"train": _train, "check": _check, "references": _references}[args.action](args)
