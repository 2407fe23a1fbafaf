"""R-PIL, ILEED and BCND through `harness run`, on the grid world and on simple-spread."""

from __future__ import annotations

import pytest

from harness.cli import main
from harness.sweep.store import read_rows

PEERS = ("rpil", "ileed", "bcnd")
TINY = [
    "--opt", "ileed.n_batches=50",
    "--opt", "ileed.restarts=2",
    "--opt", "bcnd.n_batches=50",
    "--opt", "bcnd.n_rounds=2",
]  # fmt: skip


def _run(store, *flags: str) -> list[dict]:
    argv = ["run", *flags, "--learners", ",".join(PEERS), "--seeds", "0", "--eval-episodes", "2"]
    argv += [*TINY, "--store", str(store), "--workers", "1", "--no-progress"]
    assert main(argv) == 0
    return read_rows(store)


@pytest.fixture(scope="module")
def grid_rows(tmp_path_factory):
    store = tmp_path_factory.mktemp("peers") / "grid.sqlite"
    return _run(store, "--envs", "gridworld", "--corruptions", "random", "--levels", "0,2")


@pytest.fixture(scope="module")
def spread_rows(tmp_path_factory):
    store = tmp_path_factory.mktemp("peers") / "spread.sqlite"
    flags = ["--envs", "simple-spread", "--corruptions", "traitor", "--levels", "1"]
    return _run(store, *flags, "--n-clean", "2")


@pytest.mark.parametrize("learner", PEERS)
def test_peers_run_in_a_grid_world_sweep(grid_rows, learner):
    rows = [r for r in grid_rows if r["learner"] == learner]
    assert sorted(r["n_corrupted"] for r in rows) == [0, 2]
    for row in rows:
        assert row["status"] == "ok", row["traceback"]
        assert len(row["episode_returns"]) == 2
        assert len(row["weights"]) == 10 + row["n_corrupted"]
        assert all(0 <= w <= 1 for w in row["weights"])


@pytest.mark.parametrize("learner", PEERS)
def test_peers_run_on_simple_spread_with_parameter_sharing(spread_rows, learner):
    (row,) = [r for r in spread_rows if r["learner"] == learner]
    assert row["status"] == "ok", row["traceback"]
    # 2 + 1 joint demonstrations of 3 agents: one weight per agent's trajectory.
    assert len(row["weights"]) == 9
    assert row["normalized_return"] is not None
