"""The 10 + k table of the continuous suite (issue 15), from a results store.

For each Box-action environment, corruption and k: the IQM normalized return
of RM-ENT (M chosen from the data and M = 10), BC and BCND over the seeds run
(their number in brackets: a partial store has run some labels further), RM-ENT's
detection AUROC, and how many corrupted demonstrations got weight 0 and how many
clean ones were kept, summed over the seeds. It reads the store only, so it
works on a partial run. The suite's controls (no clean demonstration, 10
random rollouts) are not 10 + k cells; the leaderboard shows them.

Usage:
    harness run --suite continuous --learners rment,rment-m10,bc,bcnd --store S
    python benchmarks/continuous_table.py --store S
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from harness.leaderboard.rows import read_store
from harness.leaderboard.stats import iqm
from harness.sweep.jobs import is_control

LABELS = ("rment", "rment-m10", "bc", "bcnd")


def table(rows: list[dict]) -> str:
    """Return the markdown table of ``rows`` (ok rows of the continuous suite)."""
    cells: dict[tuple, dict[str, list[dict]]] = defaultdict(lambda: defaultdict(list))
    for row in rows:
        control = is_control(row["corruption"], int(row["n_clean"]))
        if row["status"] == "ok" and row["label"] in LABELS and not control:
            key = (row["env"], row["corruption"], int(row["n_corrupted"]))
            cells[key][row["label"]].append(row)
    lines = [
        "| env | corruption | k | rment (N) | rment-m10 (N) | bc (N) | bcnd (N) | rment AUROC "
        "| rment: corrupted at 0 | rment: clean kept |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (env, corruption, k), by_label in sorted(cells.items()):
        scores = {
            label: f"{iqm(np.array([r['normalized_return'] for r in by_label[label]])):.2f} "
            f"({len(by_label[label])})"
            if by_label.get(label)
            else "—"
            for label in LABELS
        }
        rment = by_label.get("rment", [])
        aurocs = [r["auroc"] for r in rment if r["auroc"] is not None]
        zero = kept = bad = clean = 0
        for r in rment:
            weights = np.asarray(json.loads(r["weights"]), dtype=float)
            labels = np.asarray(json.loads(r["corrupted_labels"]), dtype=bool)
            zero += int(np.sum(weights[labels] == 0))
            bad += int(labels.sum())
            kept += int(np.sum(weights[~labels] > 0))
            clean += int((~labels).sum())
        auroc = f"{iqm(np.array(aurocs)):.2f}" if aurocs else "—"
        lines.append(
            f"| {env} | {corruption} | {k} | {scores['rment']} | {scores['rment-m10']} "
            f"| {scores['bc']} | {scores['bcnd']} | {auroc} | {zero}/{bad} | {kept}/{clean} |"
        )
    return "\n".join(lines)


def main() -> None:
    """Print the table of ``--store``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", type=Path, required=True, help="results store of the suite")
    print(table(read_store(parser.parse_args().store)))


if __name__ == "__main__":
    main()
