from __future__ import annotations

import re

import numpy as np
import pytest

from harness.learners.reward_classes import L2Ball, MultiplicativeWeights, SimplexBestResponse

# mu_expert - mu_policy on three constructed features.
MU_EXPERT = np.array([1.0, 0.5, 2.0])
MU_POLICY = np.array([-2.0, 0.5, -2.0])
GAP = MU_EXPERT - MU_POLICY  # (3, 0, 4)


def test_fem_update_is_the_normalized_gap():
    w = L2Ball().update(np.array([1.0, 0.0, 0.0]), GAP)
    np.testing.assert_allclose(w, [0.6, 0.0, 0.8])
    assert L2Ball().margin(GAP) == pytest.approx(5.0)
    # The reward divides by the number of features, as in the original code.
    np.testing.assert_allclose(L2Ball().reward_weights(w), [0.2, 0.0, 0.8 / 3])


def test_fem_keeps_its_weights_when_the_gap_closes():
    w = np.array([0.0, 1.0, 0.0])
    np.testing.assert_array_equal(L2Ball().update(w, np.zeros(3)), w)


def test_fem_starts_on_the_unit_sphere_reproducibly():
    a = L2Ball().initial(7, np.random.default_rng(3))
    b = L2Ball().initial(7, np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)
    assert np.linalg.norm(a) == pytest.approx(1.0)


def test_gtal_best_response_picks_the_largest_signed_coordinate():
    # Doubled gap [3, 0, 4, -3, 0, -4]: coordinate 2 (+phi_2) is the largest.
    w = SimplexBestResponse().update(np.zeros(6), GAP)
    np.testing.assert_array_equal(w, [0, 0, 1, 0, 0, 0])
    np.testing.assert_allclose(SimplexBestResponse().reward_weights(w), [0, 0, 1 / 6])
    assert SimplexBestResponse().margin(GAP) == 4.0


def test_gtal_best_response_takes_the_negative_copy_when_the_policy_overshoots():
    gap = np.array([0.5, -2.0, 1.0])  # doubled: [0.5, -2, 1, -0.5, 2, -1] -> index 4
    w = SimplexBestResponse().update(np.zeros(6), gap)
    np.testing.assert_array_equal(w, [0, 0, 0, 0, 1, 0])
    np.testing.assert_allclose(SimplexBestResponse().reward_weights(w), [0, -1 / 6, 0])


def test_gtal_starts_on_a_vertex():
    w = SimplexBestResponse().initial(4, np.random.default_rng(0))
    assert w.shape == (8,) and w.sum() == 1.0 and np.count_nonzero(w) == 1


def test_mwal_update_matches_multiplicative_weights():
    mw = MultiplicativeWeights(step=0.5)
    w0 = mw.initial(3, np.random.default_rng(0))
    np.testing.assert_allclose(w0, np.full(6, 1 / 6))
    np.testing.assert_allclose(mw.reward_weights(w0), np.zeros(3))
    w1 = mw.update(w0, GAP)
    expected = np.exp(0.5 * np.array([3, 0, 4, -3, 0, -4]))
    np.testing.assert_allclose(w1, expected / expected.sum())


def test_mwal_rejects_a_non_positive_step():
    with pytest.raises(ValueError, match=re.escape("step must be > 0, got 0.0")):
        MultiplicativeWeights(0.0)
