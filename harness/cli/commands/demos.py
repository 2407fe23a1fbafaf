"""``harness demos``: write a demonstration dataset directory.

* ``harness demos ENV --n N --seed S --out DIR [--deterministic]`` samples N
  expert demonstrations (stochastic expert unless ``--deterministic``).
* ``harness demos ENV --from-imitation PATH --out DIR`` imports trajectories
  that imitation's ``serialize.save`` wrote.
* ``harness demos ENV --from-minari DATASET --out DIR`` imports a local Minari
  dataset (an id or a directory; needs ``minari`` 0.4.x).

Every dataset is validated against ENV before it is written; DIR is written
atomically and an existing DIR is only replaced with ``--force``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "Sample expert demonstrations of an environment, or import imitation/Minari data."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``harness demos``."""
    parser.add_argument("env", help="registered environment name (see `harness list`)")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--n", type=int, help="number of expert demonstrations to sample")
    source.add_argument(
        "--from-imitation", type=Path, metavar="PATH", help="import an imitation dataset"
    )
    source.add_argument(
        "--from-minari", metavar="DATASET", help="import a local Minari dataset (id or directory)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the sampling (default 0)")
    parser.add_argument(
        "--deterministic", action="store_true", help="greedy expert actions instead of sampled"
    )
    parser.add_argument("--out", type=Path, required=True, help="dataset directory to create")
    parser.add_argument("--force", action="store_true", help="replace an existing --out")


def run(args: argparse.Namespace) -> int:
    """Make or import the dataset and write it; returns the exit code."""
    import numpy as np

    from harness import demos, plugins

    spec = plugins.get_env(args.env)
    try:
        if args.n is not None:
            dataset = demos.generate(spec, args.n, seed=args.seed, deterministic=args.deterministic)
        elif args.from_imitation is not None:
            dataset = demos.from_imitation(args.from_imitation, spec)
        else:
            dataset = demos.from_minari(args.from_minari, spec)
        demos.save(dataset, args.out, overwrite=args.force)
    except FileExistsError as exc:
        print(f"error: {exc} Pass --force to replace it.", file=sys.stderr)
        return 1
    except (demos.DatasetError, ValueError, ModuleNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    returns = [float(t.rews.sum()) for t in dataset.trajectories]
    print(
        f"wrote {len(dataset)} demonstrations of {spec.name} ({dataset.n_transitions} "
        f"transitions, mean return {np.mean(returns):.2f}) to {args.out}"
    )
    return 0
