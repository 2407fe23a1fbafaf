from __future__ import annotations

import re
from decimal import Decimal, getcontext

import numpy as np
import pytest
from imitation.data.types import Trajectory

from harness import plugins
from harness.learners.rpil import (
    RPIL,
    fit_weighted_logistic,
    log_demonstrated,
    responsibilities,
)

CARTPOLE = plugins.get_env("cartpole")


def test_rpil_is_registered():
    assert plugins.learners.load("rpil") is RPIL
    assert "R-PIL" in RPIL.description()


@pytest.mark.parametrize(
    ("prior", "expected"),
    [
        # r_0 = p 0.9*0.8 / (p 0.72 + (1-p) 0.1*0.2); r_1 = p 0.3 / (p 0.3 + (1-p) 0.7)
        (0.5, [0.72 / 0.74, 0.3]),
        (0.25, [0.18 / (0.18 + 0.015), 0.075 / (0.075 + 0.525)]),
    ],
)
def test_e_step_on_two_demonstrations_by_hand(prior, expected):
    pi = np.array([0.9, 0.8, 0.3])
    r = responsibilities(np.log(pi), np.log(1 - pi), np.array([0, 0, 1]), 2, prior)
    np.testing.assert_allclose(r, expected, rtol=1e-12)


def _direct_e_step(pi, demo_of_step, prior):
    """The reference's formula: raw products of probabilities."""
    out = []
    for d in range(demo_of_step.max() + 1):
        p_d = pi[demo_of_step == d]
        expert, adversary = prior * np.prod(p_d), (1 - prior) * np.prod(1 - p_d)
        with np.errstate(invalid="ignore"):
            out.append(expert / (expert + adversary))
    return np.array(out)


def test_log_space_e_step_agrees_with_the_direct_product_on_short_demonstrations():
    rng = np.random.default_rng(0)
    demo_of_step = np.repeat(np.arange(6), [1, 3, 5, 10, 20, 40])
    pi = rng.uniform(0.05, 0.95, size=len(demo_of_step))
    for prior in (0.2, 0.5, 0.9):
        direct = _direct_e_step(pi, demo_of_step, prior)
        ours = responsibilities(np.log(pi), np.log1p(-pi), demo_of_step, 6, prior)
        np.testing.assert_allclose(ours, direct, rtol=1e-9)


def test_log_space_e_step_stays_finite_where_the_direct_product_underflows():
    # 2,000 steps of probability ~0.4: both products are ~1e-800, 0.0 in doubles.
    rng = np.random.default_rng(1)
    pi = rng.uniform(0.3, 0.5, size=4000)
    demo_of_step = np.repeat([0, 1], 2000)
    assert np.all(np.isnan(_direct_e_step(pi, demo_of_step, 0.5)))
    ours = responsibilities(np.log(pi), np.log1p(-pi), demo_of_step, 2, 0.5)
    # Oracle: the same products in decimal arithmetic, which does not underflow.
    getcontext().prec = 50
    expected = []
    for d in (0, 1):
        expert = adversary = Decimal(1)
        for p in pi[demo_of_step == d]:
            expert *= Decimal(float(p))
            adversary *= 1 - Decimal(float(p))
        expected.append(float(expert / (expert + adversary)))
    assert np.all(np.isfinite(ours))
    np.testing.assert_allclose(ours, expected, rtol=1e-8, atol=1e-300)


def test_log_complement_is_exact_where_the_probability_rounds_to_one():
    # Logits 0 and 50 for two actions; action 1 has pi = 1 - e^-50 (1.0 in doubles).
    params = np.array([[0.0, 0.0], [0.0, 50.0]])
    log_expert, log_complement = log_demonstrated(params, np.zeros((1, 1)), np.array([1]))
    assert np.exp(log_expert[0]) == 1.0
    np.testing.assert_allclose(log_complement, [-50.0 - np.log1p(np.exp(-50.0))], rtol=1e-14)


def test_weighted_logistic_equals_the_fit_on_repeated_and_dropped_pairs():
    rng = np.random.default_rng(2)
    x = rng.normal(size=(40, 3))
    a = rng.integers(3, size=40)
    weights = rng.integers(0, 3, size=40).astype(float)  # 0: dropped, 2: twice
    fit = {"l2": 1e-3, "start": np.zeros((3, 4)), "max_iter": 1000, "tol": 1e-12}
    weighted = fit_weighted_logistic(x, a, weights, 3, **fit)
    repeat = np.repeat(np.arange(40), weights.astype(int))
    repeated = fit_weighted_logistic(x[repeat], a[repeat], np.ones(len(repeat)), 3, **fit)
    np.testing.assert_allclose(weighted, repeated, atol=1e-5)


@pytest.fixture(scope="module")
def cartpole_with_a_flipped_copy(cartpole_demos):
    flipped = Trajectory(
        obs=cartpole_demos[0].obs, acts=1 - cartpole_demos[0].acts, infos=None, terminal=False
    )
    return [*cartpole_demos, flipped]


@pytest.mark.parametrize("prior", ["0.5", "auto"])
def test_rpil_gives_the_flipped_copy_zero_weight_and_clones_the_controller(
    cartpole_with_a_flipped_copy, prior
):
    demos = cartpole_with_a_flipped_copy
    result = RPIL({"prior": prior}).fit(demos, CARTPOLE.task(), seed=0)
    np.testing.assert_allclose(result.weights, [1, 1, 0], atol=1e-6)
    d = result.diagnostics
    assert d["responsibilities"] == result.weights.tolist()
    assert d["converged"] and 1 <= d["iterations"] < 100
    expected_prior = 0.5 if prior == "0.5" else np.clip(result.weights.mean(), 1 / 6, 5 / 6)
    assert d["prior"] == pytest.approx(expected_prior)
    actions, _ = result.policy.predict(np.asarray(demos[1].obs[:-1]), deterministic=True)
    assert np.mean(actions == demos[1].acts) > 0.97


@pytest.mark.parametrize("prior", ["0", "1", "1.5", "half"])
def test_rpil_rejects_a_prior_outside_the_open_unit_interval(prior):
    with pytest.raises(ValueError, match=re.escape("prior must lie in (0, 1) or be 'auto'")):
        RPIL({"prior": prior})
