"""Replace (or add) rows of a committed rows CSV with the rows of a fresh store, by job key.

A job's key hashes what the job runs (suite, env, learner label and options,
corruption, counts, seed, budget), not the code, so after a learner changes
its rows are rerun into a fresh store, restricted to that learner, and
swapped into the leaderboard's ``rows.csv`` here; every other row stays
byte for byte. A store row whose key the CSV lacks is an error (it would be
a job of another suite) unless ``--add`` says the store holds new jobs of the
same suite (a learner added to it): those rows are appended. A failed row is
an error unless ``--allow-failed``.

Usage (issue #19, BC rerun after its snapshot rule changed):
    harness run --suite paper --learners bc --store /tmp/paper-bc.sqlite --workers 1
    python benchmarks/replace_rows.py --store /tmp/paper-bc.sqlite \
        --rows leaderboards/paper/rows.csv
    cd leaderboards/paper && harness leaderboard --rows rows.csv --out .

Usage (issue #13, the peers added to the paper suite):
    harness run --suite paper --learners rpil,ileed,bcnd --store /tmp/paper-peers.sqlite
    python benchmarks/replace_rows.py --add --store /tmp/paper-peers.sqlite \
        --rows leaderboards/paper/rows.csv
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

from harness.leaderboard.rows import read_csv, read_store
from harness.sweep.row import rows_csv


def replace(
    old: list[dict], new: list[dict], *, allow_failed: bool, add: bool = False
) -> list[dict]:
    """Return ``old`` with every row of ``new`` put in place of the row with its job key.

    With ``add``, the rows of ``new`` whose key ``old`` lacks follow, in store order.
    """
    by_key = {str(row["job_key"]): row for row in new}
    known = {row["job_key"] for row in old}
    unknown = [key for key in by_key if key not in known]
    if unknown and not add:
        raise SystemExit(f"{len(unknown)} store rows have no row in the CSV, e.g. {unknown[0]}.")
    failed = [key for key, row in by_key.items() if row["status"] != "ok"]
    if failed and not allow_failed:
        raise SystemExit(f"{len(failed)} store rows failed, e.g. {failed[0]}; rerun them first.")
    return [by_key.get(row["job_key"], row) for row in old] + [by_key[key] for key in unknown]


def main() -> None:
    """Swap the store's rows into the CSV and say how many of which learner changed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", type=Path, required=True, help="the fresh results store")
    parser.add_argument("--rows", type=Path, required=True, help="the rows CSV to update")
    parser.add_argument("--allow-failed", action="store_true", help="keep failed store rows")
    parser.add_argument("--add", action="store_true", help="append rows of new jobs")
    args = parser.parse_args()
    old, new = read_csv(args.rows), read_store(args.store)
    rows = replace(old, new, allow_failed=args.allow_failed, add=args.add)
    args.rows.write_text(rows_csv(rows), encoding="utf-8")
    learners = Counter(str(row["label"] or row["learner"]) for row in new)
    added = len(rows) - len(old)
    print(
        f"Replaced {len(new) - added} of {len(old)} rows and added {added} in {args.rows}: "
        f"{dict(sorted(learners.items()))}"
    )


if __name__ == "__main__":
    main()
