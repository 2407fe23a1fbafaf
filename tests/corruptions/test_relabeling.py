"""random-label and step-noise: the law of the new actions, on constructed cases."""

from __future__ import annotations

import re

import numpy as np
import pytest

from harness.corruptions.random_label import RandomLabel
from harness.corruptions.step_noise import StepNoise, noisy_steps
from harness.options import OptionError


def test_random_labels_are_uniform() -> None:
    rng = np.random.default_rng(0)
    actions = np.zeros(20_000, dtype=np.int64)
    labels = RandomLabel().relabel(actions, 4, rng)
    shares = np.bincount(labels, minlength=4) / len(labels)
    np.testing.assert_allclose(shares, 0.25, atol=0.01)


def test_random_labels_always_change_something() -> None:
    rng = np.random.default_rng(0)
    # One step and two actions: an unconditioned draw would keep it half the time.
    labels = [RandomLabel().relabel(np.asarray([1]), 2, rng).item() for _ in range(50)]
    assert labels == [0] * 50


def test_noisy_steps_follow_the_conditioned_bernoulli_law() -> None:
    rng = np.random.default_rng(1)
    length, p = 5, 0.2
    masks = np.array([noisy_steps(length, p, rng) for _ in range(20_000)])
    assert masks.any(axis=1).all()
    # Given at least one noisy step: P(step 0 noisy) = p / (1 - (1 - p)^T).
    at_least_one = 1 - (1 - p) ** length
    assert masks[:, 0].mean() == pytest.approx(p / at_least_one, abs=0.01)
    # After the first noisy step the others are independent Bernoulli(p).
    first = masks.argmax(axis=1)
    after = np.concatenate([m[f + 1 :] for m, f in zip(masks, first, strict=True)])
    assert after.mean() == pytest.approx(p, abs=0.01)
    assert noisy_steps(3, 1.0, rng).tolist() == [True, True, True]


def test_step_noise_changes_exactly_the_noisy_steps_to_other_actions() -> None:
    actions = np.full(30_000, 2, dtype=np.int64)
    labels = StepNoise({"p": "0.3"}).relabel(actions, 4, np.random.default_rng(2))
    changed = labels != actions
    assert changed.mean() == pytest.approx(0.3, abs=0.01)
    shares = np.bincount(labels[changed], minlength=4) / changed.sum()
    np.testing.assert_allclose(shares, [1 / 3, 1 / 3, 0, 1 / 3], atol=0.01)


def test_step_noise_rejects_a_probability_outside_the_unit_interval() -> None:
    with pytest.raises(OptionError, match=re.escape("step-noise option 'p' must be in (0, 1]")):
        StepNoise({"p": "0"})
    with pytest.raises(OptionError, match=re.escape("got 1.5")):
        StepNoise({"p": 1.5})
