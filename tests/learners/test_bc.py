from __future__ import annotations

import re

import numpy as np
import pytest

from harness import plugins
from harness.demos import rollouts
from harness.evaluation import evaluate
from harness.learners.bc import BC

GRID = plugins.get_env("gridworld")
CELLS = np.arange(25)


def test_bc_is_registered():
    assert plugins.learners.load("bc") is BC
    assert "imitation's BC" in BC.description()


def test_bc_clones_the_greedy_grid_expert(grid_demos):
    result = BC({"n_batches": 301}).fit(grid_demos, GRID.task(), seed=0)
    assert result.env_steps == 0
    # Greedy demos take the same 8-step path; the clone walks it to the goal.
    np.testing.assert_array_equal(evaluate(result.policy, GRID, episodes=2, seed=0).returns, -8.0)


def test_bc_records_its_learning_curve_every_100_batches_and_after_the_last(grid_demos):
    d = BC({"n_batches": 250}).fit(grid_demos, GRID.task(), seed=0).diagnostics
    curve = d["learning_curve"]
    assert d["train_pairs"] == 80 and d["batches"] == 250
    assert curve["batches"] == [1, 101, 201, 250]
    assert len(curve["log_likelihood"]) == len(curve["accuracy"]) == 4
    # One deterministic 8-step path: the clone ends up certain of every action.
    assert curve["log_likelihood"][0] < np.log(0.5) < -1e-2 < curve["log_likelihood"][-1]
    assert curve["accuracy"][-1] == 1.0


def test_bc_learns_past_the_first_batch_from_a_stochastic_expert_with_ties():
    # The grid expert picks up or right at random wherever both are optimal, so
    # no policy predicts its held-out pairs well; the old held-out-likelihood
    # rule kept the untrained first snapshot (return -25, below random).
    demos = rollouts(GRID, GRID.load_expert(0), 10, seed=0)
    cell_actions = {}
    for d in demos:
        for cell, action in zip(d.obs[:-1], d.acts, strict=False):
            cell_actions.setdefault(int(cell), set()).add(int(action))
    assert any(len(actions) > 1 for actions in cell_actions.values())  # the data has ties

    result = BC().fit(demos, GRID.task(), seed=0)
    curve = result.diagnostics["learning_curve"]
    assert curve["batches"][-1] == 1001 and result.diagnostics["batches"] == 1001
    assert curve["log_likelihood"][-1] > curve["log_likelihood"][0]
    first = BC({"n_batches": 1}).fit(demos, GRID.task(), seed=0).policy
    assert not np.allclose(
        result.policy.action_probabilities(CELLS), first.action_probabilities(CELLS)
    )
    returns = evaluate(result.policy, GRID, episodes=2, seed=0).returns
    assert returns.mean() > GRID.reference.random
    np.testing.assert_array_equal(returns, -8.0)


def test_bc_rejects_an_empty_budget(grid_demos):
    with pytest.raises(
        ValueError, match=re.escape("n_batches and check_every must be >= 1, got 0")
    ):
        BC({"n_batches": 0}).fit(grid_demos, GRID.task(), seed=0)


def test_bc_same_seed_same_policy(grid_demos):
    a = BC({"n_batches": 101}).fit(grid_demos, GRID.task(), seed=3).policy
    b = BC({"n_batches": 101}).fit(grid_demos, GRID.task(), seed=3).policy
    c = BC({"n_batches": 101}).fit(grid_demos, GRID.task(), seed=4).policy
    np.testing.assert_array_equal(a.action_probabilities(CELLS), b.action_probabilities(CELLS))
    assert not np.allclose(a.action_probabilities(CELLS), c.action_probabilities(CELLS))


def test_bc_balances_cartpole_from_box_observations(cartpole_demos):
    spec = plugins.get_env("cartpole")
    result = BC().fit(cartpole_demos, spec.task(), seed=0)
    actions, _ = result.policy.predict(np.asarray(cartpole_demos[0].obs[:-1]), deterministic=True)
    agreement = np.mean(actions == cartpole_demos[0].acts)
    assert agreement > 0.97
    assert evaluate(result.policy, spec, episodes=3, seed=0).mean > 400
