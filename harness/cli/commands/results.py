"""``harness results``: read a results store (export its rows to CSV, copy it, summarize it)."""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

HELP = "Export, copy or summarize the rows of a results store."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the subcommands of ``harness results``."""
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    export = sub.add_parser("export", help="write every row to a CSV file")
    export.add_argument("--store", type=Path, required=True, help="the results store")
    export.add_argument("--out", type=Path, required=True, help="the CSV file to write")
    copy = sub.add_parser(
        "copy", help="copy the store, consistently even while a sweep writes it (a snapshot)"
    )
    copy.add_argument("--store", type=Path, required=True, help="the results store")
    copy.add_argument(
        "--out", type=Path, required=True, help="the copy (replaced only if it is a store)"
    )
    summary = sub.add_parser("summary", help="count the jobs by suite, env, learner and status")
    summary.add_argument("--store", type=Path, required=True, help="the results store")


def _summary(rows: list[dict]) -> None:
    from rich.console import Console
    from rich.table import Table

    from harness.leaderboard.rows import label_of

    counts: Counter[tuple[str, str, str, str]] = Counter(
        (r["suite"], r["env"], label_of(r), r["status"]) for r in rows
    )
    groups = sorted({key[:3] for key in counts})
    table = Table(title=f"{len(rows)} jobs", title_justify="left")
    for column in ("suite", "env", "learner", "ok", "failed"):
        table.add_column(column, justify="right" if column in ("ok", "failed") else "left")
    for group in groups:
        table.add_row(*group, str(counts[(*group, "ok")]), str(counts[(*group, "failed")]))
    Console().print(table)


def run(args: argparse.Namespace) -> int:
    """Run the chosen action (errors go to :func:`harness.cli.main`)."""
    from harness.sweep.store import ResultsStore

    with ResultsStore.open(args.store) as store:
        if args.action == "export":
            count = store.export_csv(args.out)
            print(f"Wrote {count} rows of {args.store} to {args.out}.")
        elif args.action == "copy":
            count = store.copy_to(args.out)
            print(f"Copied {count} rows of {args.store} to {args.out}.")
        else:
            _summary(store.rows())
    return 0
