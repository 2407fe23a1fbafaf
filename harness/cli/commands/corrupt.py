"""``harness corrupt``: corrupt a demonstration dataset and write it with its ground truth."""

from __future__ import annotations

import argparse
from pathlib import Path

from harness.cli.arguments import MAX_DEMONSTRATIONS, integer
from harness.options import parse_assignments

HELP = "Corrupt some demonstrations of a dataset and write the result with its ground-truth labels."

_EPILOG = """\
examples:
  harness corrupt demos/grid --corruption action-flip --count 4 --seed 0 --out demos/grid-flip4
  harness corrupt demos/cart --corruption step-noise --count 2 --replace \\
      --opt p=0.3 --seed 1 --out demos/cart-noisy

By default K corrupted demonstrations are added to the given ones (made
from fresh expert episodes where the corruption relabels expert states);
--replace corrupts K of the given ones instead. The output's meta.json
holds the labels ('corrupted', 'sources') and a record of the corruption
under 'corruptions'. `harness list` shows every corruption.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``harness corrupt``."""
    parser.epilog = _EPILOG
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("demos", type=Path, metavar="DEMOS", help="the dataset directory to read")
    parser.add_argument(
        "--corruption", required=True, metavar="NAME", help="registry name of the corruption"
    )
    parser.add_argument(
        "--count",
        required=True,
        type=integer(1, MAX_DEMONSTRATIONS),
        metavar="K",
        help=f"corrupted demonstrations to make (1 to {MAX_DEMONSTRATIONS:,})",
    )
    parser.add_argument(
        "--replace", action="store_true", help="corrupt K of the given demonstrations, not add K"
    )
    parser.add_argument(
        "--opt",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an option of the corruption; repeatable",
    )
    parser.add_argument(
        "--seed", required=True, type=int, metavar="S", help="seed of the corruption"
    )
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="dataset to write")
    parser.add_argument(
        "--env",
        metavar="NAME",
        help="refuse DEMOS unless it is of this environment (default: the one it records)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="replace an existing DIR that is a harness dataset directory (or empty)",
    )
    parser.add_argument(
        "--no-checksums",
        action="store_true",
        help="read DEMOS even if its meta.json lists no checksums or they do not match "
        "(still as data only)",
    )


def run(args: argparse.Namespace) -> int:
    """Corrupt the dataset and write it (errors go to :func:`harness.cli.main`)."""
    from harness import plugins
    from harness.demos import load, read_env_name, save

    corruption = plugins.make_corruption(args.corruption, parse_assignments(args.opt))
    spec = plugins.get_env(args.env or read_env_name(args.demos))
    demos = load(args.demos, spec, verify=not args.no_checksums)
    out = corruption.apply(demos, spec, args.count, seed=args.seed, replace=args.replace)
    save(out, args.out, overwrite=args.force)
    how = "replaced" if args.replace else "added"
    print(
        f"Wrote {len(out)} demonstrations of '{out.env}' to {args.out}: {args.count} {how} "
        f"by '{corruption.label}', {int(out.corrupted.sum())} corrupted in all."
    )
    return 0
