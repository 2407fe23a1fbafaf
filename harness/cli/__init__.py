"""The ``harness`` command line.

Each subcommand lives in its own module of :mod:`harness.cli.commands` and
exposes ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``;
this module finds them, so adding a command touches no other file.

Errors have one path, here: a bad input (a malformed file, an unknown name, a
wrong option, a path that cannot be written) is reported in one line naming
the file, field or flag, with exit code 2, as argparse does for a bad flag.
``harness --debug COMMAND`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from harness import __version__
from harness.cli import commands

#: Exit code of a bad input (argparse's own for a bad flag).
USAGE_ERROR = 2
#: Exit code of an unexpected error (a bug): its traceback is shown with --debug.
INTERNAL_ERROR = 1
INTERRUPTED = 130


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of ``harness`` with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="harness",
        description="Benchmark imitation learners on demonstrations of which some are wrong.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument(
        "--debug", action="store_true", help="show the traceback of an error (before COMMAND)"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        name = getattr(module, "NAME", info.name)
        command = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(command)
        command.set_defaults(_run=module.run)
    return parser


def _input_errors() -> tuple[type[BaseException], ...]:
    """The exception types that mean a bad input, not a bug.

    ``ValueError`` covers DatasetError, OptionError, SpecError, RowError and the
    other validation errors, which all say what to fix; ``OSError`` covers a path
    that is missing, read-only or under a file (its message names the path).
    """
    from harness.registry import RegistryError
    from harness.sweep.executors import WorkerStartupError
    from harness.sweep.store import StoreError

    return (ValueError, OSError, RegistryError, StoreError, WorkerStartupError, ImportError)


def one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line."""
    text = " ".join(line.strip() for line in str(exc).splitlines() if line.strip())
    return text or type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the process exit code."""
    args = build_parser().parse_args(argv)
    if args.debug:
        return int(args._run(args) or 0)
    prefix = f"harness {args.command}"
    try:
        return int(args._run(args) or 0)
    except KeyboardInterrupt:
        print(f"{prefix}: interrupted.", file=sys.stderr)
        return INTERRUPTED
    except _input_errors() as exc:
        print(f"{prefix}: error: {one_line(exc)}", file=sys.stderr)
        return USAGE_ERROR
    except Exception as exc:
        print(
            f"{prefix}: internal error: {type(exc).__name__}: {one_line(exc)} "
            "(run `harness --debug ...` for the traceback, and please report it).",
            file=sys.stderr,
        )
        return INTERNAL_ERROR


if __name__ == "__main__":
    sys.exit(main())
