"""``harness bench``: run a shipped benchmark suite and write its leaderboard.

With no arguments it runs the ``quick`` suite (a few minutes on two cores)
into ``results/quick.sqlite`` and writes ``leaderboards/quick/``. Running it
again reuses the rows already in the store, so an interrupted benchmark
resumes and a finished one only rewrites the leaderboard.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from harness.cli.arguments import integer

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
    parser.add_argument(
        "--workers", type=integer(1), help="worker processes (default: one per core)"
    )
    parser.add_argument(
        "--replace-changed",
        action="store_true",
        help="rerun labels whose settings changed since their rows were stored (see harness run)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="write the leaderboard into an existing --out that is not a leaderboard directory",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Run the suite, then write the leaderboard of the suite's jobs in the store.

    Exits 0 when every job succeeded, 1 when some failed (the leaderboard is
    written anyway and counts them), 130 when interrupted (no leaderboard);
    a bad suite, store or output directory goes to :func:`harness.cli.main` (exit 2).
    """
    from rich.console import Console

    from harness.cli.commands.leaderboard import write_leaderboard
    from harness.leaderboard.output import check_out
    from harness.leaderboard.rows import read_store
    from harness.sweep.runner import print_summary, run_sweep
    from harness.sweep.suites import load_suite

    console = Console()
    spec = load_suite(args.suite)
    store = args.store or Path("results") / f"{spec.name}.sqlite"
    out = args.out or Path("leaderboards") / spec.name
    # Before the sweep: an hour of jobs should not end in "cannot write there".
    check_out(out, force=args.force)
    summary = run_sweep(
        spec,
        store,
        workers=args.workers,
        replace_changed=args.replace_changed,
        console=console,
        progress=not args.no_progress,
    )
    print_summary(summary, console)
    if summary.interrupted:
        return summary.exit_code
    # Only this suite's current jobs: rows of an older version of the suite
    # file (other budgets, say) may share the store and the suite name.
    keys = {job.key for job in spec.jobs()}
    rows = [row for row in read_store(store) if row["job_key"] in keys]
    written = write_leaderboard(rows, str(store), out, spec.reference, force=args.force)
    console.print(f"Leaderboard: {len(written)} files in {out} ({out / 'README.md'}).")
    return summary.exit_code
