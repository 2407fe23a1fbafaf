"""``harness leaderboard``: write a suite's leaderboard directory from a store or a rows CSV."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

HELP = "Write the leaderboard (tables, plots, README) of a suite's results."

_EPILOG = """\
examples:
  harness leaderboard --store results/quick.sqlite --out leaderboards/quick
  harness leaderboard --rows leaderboards/quick/rows.csv --out leaderboards/quick
  cd leaderboards/paper && harness leaderboard --rows rows.csv --out .

The same rows always give byte-identical files.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``harness leaderboard``."""
    parser.epilog = _EPILOG
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--store", type=Path, help="a results store (SQLite)")
    source.add_argument("--rows", type=Path, help="a CSV of raw rows (harness results export)")
    parser.add_argument("--suite", help="the suite to report, when the rows hold several")
    parser.add_argument("--out", type=Path, required=True, help="the directory to write")


def select_suite(rows: Sequence[dict[str, Any]], suite: str | None, source: str) -> list[dict]:
    """Return the rows of ``suite``, or all rows when they hold exactly one suite.

    Raises:
        ValueError: No rows, no rows of ``suite``, or several suites and none chosen.

    """
    from harness.leaderboard.rows import suites_of

    suites = suites_of(rows)
    if not suites:
        raise ValueError(f"{source} holds no result rows.")
    if suite is None:
        if len(suites) > 1:
            raise ValueError(
                f"{source} holds rows of several suites ({', '.join(suites)}); "
                f"choose one with --suite."
            )
        return list(rows)
    chosen = [row for row in rows if str(row["suite"]) == suite]
    if not chosen:
        raise ValueError(f"{source} has no rows of suite '{suite}'; it has {', '.join(suites)}.")
    return chosen


def write_leaderboard(rows: Sequence[dict[str, Any]], source: str, out: Path) -> list[Path]:
    """Render the rows' leaderboard into ``out``; return the files written."""
    from harness.leaderboard import report

    files = report.render(rows, source=source)
    return report.write(files, out)


def run(args: argparse.Namespace) -> int:
    """Write the leaderboard; exit 2 when the rows cannot be read."""
    from harness.leaderboard.rows import read_csv, read_store
    from harness.sweep.store import StoreError

    try:
        if args.store is not None:
            source = str(args.store)
            rows = read_store(args.store)
        else:
            source = str(args.rows)
            if not args.rows.is_file():
                raise FileNotFoundError(f"No rows CSV at {args.rows}.")
            rows = read_csv(args.rows)
        rows = select_suite(rows, args.suite, source)
        written = write_leaderboard(rows, source, args.out)
    except (StoreError, OSError, ValueError) as exc:
        # RowError is a ValueError naming the file, row and field.
        print(f"harness leaderboard: error: {exc}", file=sys.stderr)
        return 2
    print(f"Wrote {len(written)} files from {len(rows)} rows of {source}: {args.out / 'README.md'}")
    return 0
