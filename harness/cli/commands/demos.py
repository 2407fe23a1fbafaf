"""``harness demos``: write a demonstration dataset directory.

* ``harness demos ENV --n N --seed S --out DIR [--deterministic]`` samples N
  expert demonstrations (stochastic expert unless ``--deterministic``).
* ``harness demos ENV --from-imitation PATH --out DIR`` imports trajectories
  that imitation's ``serialize.save`` wrote: a directory, or an old ``.npz``
  file, read as data only. An old pickle file is refused unless
  ``--allow-pickle`` is given (unpickling runs code from the file).
* ``harness demos ENV --from-minari DATASET --out DIR`` imports a local Minari
  dataset (an id or a directory; needs ``minari`` 0.4.x).

Every dataset is validated against ENV before it is written; DIR is written
atomically. ``--force`` replaces an existing DIR only if it is a harness
dataset directory (or empty); any other file or directory is left alone.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from harness.cli.arguments import MAX_DEMONSTRATIONS, integer

HELP = "Sample expert demonstrations of an environment, or import imitation/Minari data."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``harness demos``."""
    parser.add_argument("env", help="registered environment name (see `harness list`)")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument(
        "--n",
        type=integer(1, MAX_DEMONSTRATIONS),
        help=f"number of expert demonstrations to sample (1 to {MAX_DEMONSTRATIONS:,})",
    )
    source.add_argument(
        "--from-imitation", type=Path, metavar="PATH", help="import an imitation dataset"
    )
    source.add_argument(
        "--from-minari", metavar="DATASET", help="import a local Minari dataset (id or directory)"
    )
    parser.add_argument(
        "--allow-pickle",
        action="store_true",
        help="let --from-imitation unpickle an old imitation pickle file: this runs code "
        "from the file, so only for files you trust",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the sampling (default 0)")
    parser.add_argument(
        "--deterministic",
        action="store_true",
        help="greedy expert actions (default: sampled, unless the env demonstrates greedily)",
    )
    parser.add_argument("--out", type=Path, required=True, help="dataset directory to create")
    parser.add_argument(
        "--force",
        action="store_true",
        help="replace an existing --out that is a harness dataset directory (or empty)",
    )


def run(args: argparse.Namespace) -> int:
    """Make or import the dataset and write it; returns the exit code."""
    import warnings

    import numpy as np

    from harness import demos, plugins

    if args.allow_pickle and args.from_imitation is None:
        raise ValueError("--allow-pickle only applies to --from-imitation.")
    spec = plugins.get_env(args.env)
    if args.n is not None:
        # Without the flag the environment decides (its `greedy_demonstrations`).
        greedy = True if args.deterministic else None
        dataset = demos.generate(spec, args.n, seed=args.seed, deterministic=greedy)
    elif args.from_imitation is not None:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", demos.UnsafeImportWarning)
            dataset = demos.from_imitation(
                args.from_imitation, spec, allow_pickle=args.allow_pickle
            )
        for warning in caught:
            print(f"warning: {warning.message}", file=sys.stderr)
    else:
        dataset = demos.from_minari(args.from_minari, spec)
    try:
        demos.save(dataset, args.out, overwrite=args.force)
    except FileExistsError as exc:
        if isinstance(exc, demos.DestinationError):
            raise
        raise FileExistsError(f"{exc} Pass --force to replace it.") from exc
    returns = [float(t.rews.sum()) for t in dataset.trajectories]
    print(
        f"wrote {len(dataset)} demonstrations of {spec.name} ({dataset.n_transitions} "
        f"transitions, mean return {np.mean(returns):.2f}) to {args.out}"
    )
    return 0
