"""Whether the installed RM-ENT makes the decisions recorded in a ``rment_robust.py`` table.

A change meant to make RM-ENT faster without changing what it decides is
checked here: every cell of ``--rows`` (a ``rows.jsonl`` written by
``benchmarks/rment_robust.py``) is rebuilt as that script builds it (the same
clean demonstrations, corruption and seed), RM-ENT is fitted with the cell's
options, and its decisions are compared with the recorded ones: ``M`` (the
trusted mass), the feature map chosen, the corrupted demonstrations kept and
the clean ones dropped. No policy is evaluated (the policy is a fit to the
same weights and map). Prints one line per differing cell and the total fit
time before and after (the recorded times ran on a loaded machine: compare
them only roughly).

Usage:
    python benchmarks/rment_same_decisions.py --rows benchmarks/results/rment-robust/rows.jsonl
    python benchmarks/rment_same_decisions.py --rows ROWS --part 0 --parts 2   # half the cells
"""

from __future__ import annotations

import argparse
import functools
import json
from pathlib import Path

from rment_robust import N_CLEAN, decisions, fit_cell

from harness import plugins
from harness.demos import generate

COMPARED = ("M", "features", "corrupted_kept", "clean_dropped")


@functools.lru_cache(maxsize=1)
def clean_demos(env: str, seed: int):
    """The cell's clean demonstrations (consecutive rows share them)."""
    return generate(plugins.get_env(env), N_CLEAN, seed=seed)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=Path, required=True, help="rows.jsonl of rment_robust.py")
    parser.add_argument("--part", type=int, default=0, help="this process's share (0-based)")
    parser.add_argument("--parts", type=int, default=1, help="shares the cells are split into")
    args = parser.parse_args(argv)
    rows = [json.loads(line) for line in args.rows.read_text().splitlines() if line.strip()]
    mine = [row for i, row in enumerate(rows) if i % args.parts == args.part]
    differ, before, after = 0, 0.0, 0.0
    for row in mine:
        clean = clean_demos(row["env"], row["seed"])
        result, bad = fit_cell(
            row["env"], row["corruption"], row["k"], row["seed"], row["options"], clean
        )
        found = decisions(result, bad)
        before, after = before + row["fit_seconds"], after + result.fit_seconds
        changed = {k: (row[k], found[k]) for k in COMPARED if row[k] != found[k]}
        if changed:
            differ += 1
            cell = f"{row['section']} {row['env']} {row['corruption']} k={row['k']}"
            print(f"differs: {cell} seed {row['seed']}: {changed}", flush=True)
    print(
        f"{len(mine)} cells (part {args.part} of {args.parts}): {differ} differ in "
        f"{', '.join(COMPARED)}; fit seconds recorded {before:.1f}, now {after:.1f}"
    )
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
