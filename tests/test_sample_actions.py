"""The inverse-CDF action sampler the built-in policies share."""

from __future__ import annotations

import numpy as np

from harness.policy import sample_actions
from harness.trial import finite_or_none


def test_certain_rows_give_their_action() -> None:
    probabilities = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    actions = sample_actions(probabilities, np.random.default_rng(0))
    assert actions.tolist() == [0, 2, 1]


def test_frequencies_follow_the_probabilities() -> None:
    probabilities = np.tile([0.2, 0.5, 0.3], (20_000, 1))
    counts = np.bincount(sample_actions(probabilities, np.random.default_rng(1)), minlength=3)
    np.testing.assert_allclose(counts / 20_000, [0.2, 0.5, 0.3], atol=0.015)


def test_a_row_summing_below_one_still_gives_a_valid_action() -> None:
    # A draw above the row's rounded total must not index past the last action.
    probabilities = np.full((1000, 2), 0.25)
    actions = sample_actions(probabilities, np.random.default_rng(2))
    assert set(actions.tolist()) == {0, 1}
    assert (actions == 1).mean() > 0.7  # every draw above 0.25 lands on the last action


def test_same_seed_same_actions() -> None:
    probabilities = np.tile([0.1, 0.6, 0.3], (50, 1))
    first = sample_actions(probabilities, np.random.default_rng(3))
    again = sample_actions(probabilities, np.random.default_rng(3))
    assert first.tolist() == again.tolist()


def test_non_finite_numbers_are_not_stored() -> None:
    assert finite_or_none(float("nan")) is None
    assert finite_or_none(float("inf")) is None
    assert finite_or_none(None) is None
    assert finite_or_none(np.float32(0.5)) == 0.5
