from __future__ import annotations

import re

import numpy as np
import pytest
from imitation.data.types import Trajectory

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


def test_bc_checks_validation_every_100_batches_and_keeps_the_best(grid_demos):
    d = BC({"n_batches": 250}).fit(grid_demos, GRID.task(), seed=0).diagnostics
    assert d["checks"] == [1, 101, 201]
    assert d["train_pairs"] == 56 and d["validation_pairs"] == 24
    assert d["best_batch"] == d["checks"][int(np.argmax(d["validation_log_likelihood"]))]


def test_bc_returns_an_early_snapshot_when_later_ones_overfit():
    # The stochastic expert splits between two optimal moves; with 80 pairs the
    # network memorizes the training split and validates worse after batch 1.
    demos = rollouts(GRID, GRID.load_expert(0), 10, seed=0)
    late = BC({"n_batches": 301}).fit(demos, GRID.task(), seed=0)
    first = BC({"n_batches": 1}).fit(demos, GRID.task(), seed=0)
    assert late.diagnostics["best_batch"] == 1
    np.testing.assert_array_equal(
        late.policy.action_probabilities(CELLS), first.policy.action_probabilities(CELLS)
    )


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


def test_bc_needs_pairs_for_both_splits(grid_demos):
    demo = grid_demos[0]
    one_step = [Trajectory(obs=demo.obs[:2], acts=demo.acts[:1], infos=None, terminal=False)]
    with pytest.raises(ValueError, match=re.escape("BC cannot split 1 transitions")):
        BC().fit(one_step, GRID.task(), seed=0)
