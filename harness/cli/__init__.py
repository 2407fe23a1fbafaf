"""The ``harness`` command line.

Each subcommand lives in its own module of :mod:`harness.cli.commands` and
exposes ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``;
this module finds them, so adding a command touches no other file.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from harness import __version__
from harness.cli import commands


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of ``harness`` with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="harness",
        description="Benchmark imitation learners on demonstrations of which some are wrong.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        name = getattr(module, "NAME", info.name)
        command = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(command)
        command.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the process exit code."""
    args = build_parser().parse_args(argv)
    return int(args._run(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
