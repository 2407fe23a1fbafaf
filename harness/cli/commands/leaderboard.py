"""``harness leaderboard``: write a suite's leaderboard directory from a store or a rows CSV."""

from __future__ import annotations

import argparse
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from harness.sweep.spec import SweepSpec

HELP = "Write the leaderboard (tables, plots, README) of a suite's results."

_EPILOG = """\
examples:
  harness leaderboard --store results/quick.sqlite --out leaderboards/quick
  harness leaderboard --rows leaderboards/quick/rows.csv --out leaderboards/quick
  cd leaderboards/paper && harness leaderboard --rows rows.csv --out .
  harness leaderboard --store S.sqlite --labels rment,bc --out boards/rment-bc

The same rows always give byte-identical files. DIR must be new, empty or a
leaderboard directory (it holds a .harness-leaderboard marker); --force writes
into any other directory. Only files an earlier leaderboard wrote are ever
deleted.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``harness leaderboard``."""
    parser.epilog = _EPILOG
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--store", type=Path, help="a results store (SQLite)")
    source.add_argument("--rows", type=Path, help="a CSV of raw rows (harness results export)")
    parser.add_argument("--suite", help="the suite to report, when the rows hold several")
    parser.add_argument(
        "--labels",
        help="only these learner labels, comma-separated (default: every label of the suite)",
    )
    parser.add_argument("--out", type=Path, required=True, help="the directory to write")
    parser.add_argument(
        "--reference",
        metavar="LEARNER",
        help="registry name of the learner compared with every other one (default: the "
        "shipped suite's reference, else the first learner label's learner)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="write into an existing directory that is not a leaderboard directory "
        "(replacing its files of the same names; nothing else is deleted)",
    )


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


def select_labels(rows: Sequence[dict[str, Any]], labels: str | None, source: str) -> list[dict]:
    """Return the rows of the comma-separated learner ``labels``, or all rows when ``None``.

    The leaderboard of a subset is a leaderboard of its own: its ``rows.csv``
    holds only the chosen labels' rows, so it regenerates without the flag.

    Raises:
        ValueError: No label given, or one with no rows (the message lists those there are).

    """
    from harness.leaderboard.rows import label_of

    if labels is None:
        return list(rows)
    wanted = {name.strip() for name in labels.split(",")} - {""}
    present = {label_of(row) for row in rows}
    missing = sorted(wanted - present)
    if not wanted or missing:
        raise ValueError(
            f"--labels: {source} has no rows of label {', '.join(missing) or '(none given)'}; "
            f"it has {', '.join(sorted(present))}."
        )
    return [row for row in rows if label_of(row) in wanted]


def _shipped_suite(rows: Sequence[dict[str, Any]]) -> SweepSpec | None:
    """Return the shipped suite the rows belong to, or None if it is not shipped."""
    from harness.sweep.suites import list_suites, load_suite

    name = str(rows[0]["suite"])
    return load_suite(name) if name in list_suites() else None


def suite_reference(rows: Sequence[dict[str, Any]]) -> str | None:
    """Return the reference learner of the shipped suite the rows belong to, if it is shipped."""
    suite = _shipped_suite(rows)
    return None if suite is None else suite.reference


def missing_jobs_of(rows: Sequence[dict[str, Any]]) -> dict[str, int]:
    """Count, by label, the jobs of the rows' shipped suite that have no row among them.

    A board made from an unfinished sweep, or from some labels only, then says
    so. Empty when every job has a row, when the suite is not shipped, and when
    its jobs cannot be listed here because one of its learners or corruptions
    is not installed (a board is still made from the rows).
    """
    from harness.sweep.jobs import SpecError

    suite = _shipped_suite(rows)
    if suite is None:
        return {}
    try:
        jobs = suite.jobs()
    except SpecError:
        return {}
    present = {str(row["job_key"]) for row in rows}
    missing = Counter(job.label for job in jobs if job.key not in present)
    return dict(sorted(missing.items()))


def default_reference_of(rows: Sequence[dict[str, Any]]) -> tuple[str, bool]:
    """Return the learner compared with the others by default, and whether it is the suite's.

    The shipped suite's reference when it has rows, else the learner of the
    first label (the README's regeneration command then names it).
    """
    from harness.leaderboard.rows import label_of

    reference = suite_reference(rows)
    if reference is not None and reference in {str(row["learner"]) for row in rows}:
        return reference, True
    first = min(rows, key=lambda row: (label_of(row), row["job_key"]))
    return str(first["learner"]), False


def write_leaderboard(
    rows: Sequence[dict[str, Any]],
    source: str,
    out: Path,
    reference: str | None = None,
    *,
    force: bool = False,
) -> list[Path]:
    """Render the rows' leaderboard into ``out``; return the files written.

    Args:
        rows: The raw rows of one suite.
        source: Where they come from, for messages.
        out: The directory to write.
        reference: The learner compared with the others; by default the
            shipped suite's reference if it has rows, else the learner of the
            first label.
        force: Write into an existing directory that is not a leaderboard's.

    """
    from harness.leaderboard import output, report

    output.check_out(out, force=force)
    default_reference, is_default = default_reference_of(rows)
    chosen = reference or default_reference
    files = report.render(
        rows,
        source=source,
        reference_learner=chosen,
        reference_is_default=is_default and chosen == default_reference,
        missing_jobs=missing_jobs_of(rows),
    )
    return output.write(files, out, force=force)


def run(args: argparse.Namespace) -> int:
    """Write the leaderboard (errors go to :func:`harness.cli.main`)."""
    from harness.envs.references import warn_unnormalized
    from harness.leaderboard.rows import read_csv, read_store

    if args.store is not None:
        source = str(args.store)
        rows = read_store(args.store)
    else:
        source = str(args.rows)
        if not args.rows.is_file():
            raise FileNotFoundError(f"No rows CSV at {args.rows}.")
        rows = read_csv(args.rows)
    rows = select_labels(select_suite(rows, args.suite, source), args.labels, source)
    warn_unnormalized(rows)
    written = write_leaderboard(rows, source, args.out, args.reference, force=args.force)
    print(f"Wrote {len(written)} files from {len(rows)} rows of {source}: {args.out / 'README.md'}")
    return 0
