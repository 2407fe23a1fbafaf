"""RM-ENT and BC on simple-spread through `harness run`, with the traitor corruption."""

from __future__ import annotations

import pytest

from harness.cli import main
from harness.sweep.store import read_rows


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    store = tmp_path_factory.mktemp("spread") / "spread.sqlite"
    flags = [
        "run",
        "--envs", "simple-spread",
        "--learners", "rment,bc",
        "--corruptions", "traitor",
        "--levels", "2",
        "--n-clean", "3",
        "--seeds", "0",
        "--eval-episodes", "3",
        "--opt", "bc.n_batches=51",
        "--opt", "bc.check_every=25",
        "--store", str(store),
        "--workers", "1",
        "--no-progress",
    ]  # fmt: skip
    assert main(flags) == 0
    return {r["learner"]: r for r in read_rows(store)}


@pytest.mark.parametrize("learner", ["rment", "bc"])
def test_learners_run_end_to_end_on_simple_spread(rows, learner) -> None:
    row = rows[learner]
    assert row["status"] == "ok", row["traceback"]
    assert (row["env"], row["corruption"], row["n_corrupted"]) == ("simple-spread", "traitor", 2)
    assert len(row["episode_returns"]) == 3
    assert row["normalized_return"] is not None
    # Per-agent trajectories: 3 joint demonstrations are 9, two traitor ones add 6,
    # of which exactly one per joint demonstration (the traitor) is labeled.
    labels = row["corrupted_labels"]
    assert len(labels) == 15 and labels[:9] == [False] * 9
    assert sum(labels[9:12]) == 1 and sum(labels[12:15]) == 1


def test_rment_reports_one_weight_per_agent_trajectory(rows) -> None:
    row = rows["rment"]
    assert len(row["weights"]) == 15
    assert row["auroc"] is not None
