"""``harness bench``: run a shipped benchmark suite and write its leaderboard.

With no arguments it runs the ``quick`` suite (a few minutes on two cores)
into ``results/quick.sqlite`` and writes ``leaderboards/quick/``. Running it
again reuses the rows already in the store, so an interrupted benchmark
resumes and a finished one only rewrites the leaderboard.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "Run a benchmark suite (default: quick) and write its leaderboard directory."

_EPILOG = """\
examples:
  harness bench                      # quick suite -> leaderboards/quick/
  harness bench --suite paper        # paper suite (about 2 hours on 2 cores)
  harness bench --suite my.toml --store results/my.sqlite --out leaderboards/my
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``harness bench``."""
    parser.epilog = _EPILOG
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument(
        "--suite", default="quick", help="a shipped suite's name or a suite TOML file"
    )
    parser.add_argument("--store", type=Path, help="results store (default: results/SUITE.sqlite)")
    parser.add_argument(
        "--out", type=Path, help="leaderboard directory (default: leaderboards/SUITE)"
    )
    parser.add_argument("--workers", type=int, help="worker processes (default: one per core)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Run the suite, then write the leaderboard of the suite's jobs in the store.

    Exits 0 when every job succeeded, 1 when some failed (the leaderboard is
    written anyway and counts them), 130 when interrupted (no leaderboard), 2 on
    a bad suite or store.
    """
    from rich.console import Console

    from harness.cli.commands.leaderboard import write_leaderboard
    from harness.leaderboard.rows import read_store
    from harness.sweep.executors import WorkerStartupError
    from harness.sweep.runner import print_summary, run_sweep
    from harness.sweep.spec import load_suite
    from harness.sweep.store import StoreError

    console = Console()
    try:
        spec = load_suite(args.suite)
        store = args.store or Path("results") / f"{spec.name}.sqlite"
        out = args.out or Path("leaderboards") / spec.name
        summary = run_sweep(
            spec, store, workers=args.workers, console=console, progress=not args.no_progress
        )
        print_summary(summary, console)
        if summary.interrupted:
            return summary.exit_code
        # Only this suite's current jobs: rows of an older version of the suite
        # file (other budgets, say) may share the store and the suite name.
        keys = {job.key for job in spec.jobs()}
        rows = [row for row in read_store(store) if row["job_key"] in keys]
        written = write_leaderboard(rows, str(store), out)
    except (StoreError, OSError, ValueError, WorkerStartupError) as exc:
        # SpecError and RowError are ValueErrors naming file and field.
        print(f"harness bench: error: {exc}", file=sys.stderr)
        return 2
    console.print(f"Leaderboard: {len(written)} files in {out} ({out / 'README.md'}).")
    return summary.exit_code
