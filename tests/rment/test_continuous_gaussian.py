"""The linear-Gaussian model of RM-ENT for Box actions, on synthetic linear-Gaussian data."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy import integrate, stats

from rment_plugin.auto_m import BeatsUniform, solve_auto
from rment_plugin.data import StackedDemos
from rment_plugin.gaussian import SQUASH_EDGE, GaussianModel, GaussianParams
from rment_plugin.solver import Search, SearchSettings, solve_top_m

#: The true mean map (2 state features and a bias, 2 action dimensions) and noise factor.
TRUE_W = np.array([[0.3, -0.2], [0.1, 0.4], [-0.2, 0.1]])
TRUE_L = np.array([[0.10, 0.0], [0.05, 0.08]])
D, T = 10, 200


def synthetic(mirrored: int = 0, seed: int = 0) -> StackedDemos:
    """``D`` demonstrations of ``T`` steps of ``a = Wᵀ phi + L z`` in the box [-1, 1]²;
    the last ``mirrored`` ones have their actions mirrored (``a -> -a``)."""
    rng = np.random.default_rng(seed)
    phi = np.c_[rng.uniform(-1, 1, size=(D * T, 2)), np.ones(D * T)]
    actions = phi @ TRUE_W + rng.standard_normal((D * T, 2)) @ TRUE_L.T
    demo = np.repeat(np.arange(D), T)
    actions[demo >= D - mirrored] *= -1
    assert np.abs(actions).max() < 1  # the synthetic actions never reach the bounds
    return StackedDemos(phi, actions, demo, np.full(D, T), 2)


BOX = GaussianModel(low=-np.ones(2), high=np.ones(2))


def test_the_fit_recovers_the_true_mean_map_and_covariance() -> None:
    data = synthetic()
    fit = BOX.fit(data, np.full(D, 1 / D), 1e-8)
    # Oracle: ordinary least squares and the residual covariance, by NumPy alone.
    w_ols = np.linalg.lstsq(data.features, data.actions, rcond=None)[0]
    residuals = data.actions - data.features @ w_ols
    np.testing.assert_allclose(fit.params.mean_map, w_ols, atol=1e-6)
    np.testing.assert_allclose(
        fit.params.covariance, residuals.T @ residuals / len(residuals), atol=1e-7
    )
    # Against the truth, with N = 2000 transitions: a coefficient's standard
    # error is about sigma / sqrt(N var(phi)) = 0.11 / sqrt(2000 / 3) = 0.004,
    # a covariance entry's about sigma^2 sqrt(2 / N) = 4e-4; 5 standard errors.
    np.testing.assert_allclose(fit.params.mean_map, TRUE_W, atol=0.02)
    np.testing.assert_allclose(fit.params.covariance, TRUE_L @ TRUE_L.T, atol=2e-3)
    # c_d is the average Gaussian log-likelihood, computed here from its formula.
    cov = fit.params.covariance
    r = data.actions[:T] - data.features[:T] @ fit.params.mean_map
    quad = np.einsum("ni,ij,nj->n", r, np.linalg.inv(cov), r)
    expected = np.mean(-0.5 * (quad + math.log(np.linalg.det(cov)) + 2 * math.log(2 * math.pi)))
    assert BOX.demo_scores(data, fit.params)[0] == pytest.approx(expected, rel=1e-10)
    assert fit.value == pytest.approx(-np.mean(BOX.demo_scores(data, fit.params)), abs=1e-6)


def test_weights_enter_as_per_transition_weights() -> None:
    data = synthetic(seed=1)
    weights = np.r_[np.full(5, 0.2), np.zeros(5)]
    fit = BOX.fit(data, weights, 1e-8)
    first = slice(0, 5 * T)
    w_ols = np.linalg.lstsq(data.features[first], data.actions[first], rcond=None)[0]
    np.testing.assert_allclose(fit.params.mean_map, w_ols, atol=1e-6)


@pytest.mark.parametrize("m", [7, "auto"])
def test_planted_mirrored_demonstrations_get_weight_exactly_zero(m) -> None:
    data = synthetic(mirrored=3)
    settings = SearchSettings(l2=1e-3)
    if m == "auto":
        solution = solve_auto(data, settings, model=BOX)
    else:
        solution = solve_top_m(data, m, settings, model=BOX)
    assert solution.weights.tolist() == [1.0] * 7 + [0.0] * 3
    # The mirrored ones score far below chance (log 1/4) under the clean fit, the clean above.
    assert np.all(solution.scores[:7] > BOX.chance(data) + 1.5)
    assert np.all(solution.scores[7:] < BOX.chance(data) - 10)


#: A noisier linear expert for the two-group case, in the box [-3, 3]².
NOISY_W = np.array([[0.8, -0.5], [0.4, 0.9], [-0.2, 0.1]])
WIDE_BOX = GaussianModel(low=-3 * np.ones(2), high=3 * np.ones(2))


def expert_and_constant(n_clean: int, n_constant: int, seed: int) -> StackedDemos:
    """``n_clean`` noisy linear-expert demonstrations (noise 0.45), then ``n_constant`` of a
    nearly constant action (2.5, -2.5) on the same kind of states (noise 0.02), 50 steps each."""
    rng = np.random.default_rng(seed)
    n, steps = n_clean + n_constant, 50
    phi = np.c_[rng.uniform(-1, 1, size=(n * steps, 2)), np.ones(n * steps)]
    demo = np.repeat(np.arange(n), steps)
    actions = phi @ NOISY_W + 0.45 * rng.standard_normal((n * steps, 2))
    constant = demo >= n_clean
    actions[constant] = [2.5, -2.5] + 0.02 * rng.standard_normal((int(constant.sum()), 2))
    return StackedDemos(phi, np.clip(actions, -2.99, 2.99), demo, np.full(n, steps), 2)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_automatic_rule_keeps_the_larger_of_two_coherent_groups(seed) -> None:
    # A constant wrong policy is far more predictable than the noisy expert, so
    # its 4 demonstrations alone gain more over chance than the expert's 10:
    # the search's best set is the wrong group, and the rule must find the
    # larger one among the dropped demonstrations.
    data = expert_and_constant(10, 4, seed)
    settings = SearchSettings(l2=1e-3)
    step = BeatsUniform(baseline=-WIDE_BOX.chance(data), l2=settings.l2, model=WIDE_BOX)
    assert (
        Search(data, step, settings, 0, WIDE_BOX).run().weights.tolist() == [0.0] * 10 + [1.0] * 4
    )
    solution = solve_auto(data, settings, model=WIDE_BOX)
    assert solution.weights.tolist() == [1.0] * 10 + [0.0] * 4
    assert solution.groups == (10,)
    # Under the expert's own fit every expert demonstration beats chance and
    # every constant one falls below it: a fixed point of the rule.
    fit = WIDE_BOX.fit(data, np.r_[np.full(10, 0.1), np.zeros(4)], settings.l2)
    scores = WIDE_BOX.demo_scores(data, fit.params)
    assert np.all(scores[:10] > WIDE_BOX.chance(data)) and np.all(
        scores[10:] < WIDE_BOX.chance(data)
    )


def test_two_coherent_groups_of_equal_size_are_not_second_guessed() -> None:
    # The larger-group step needs the dropped demonstrations to outnumber the
    # trusted ones; at 5 and 5 the search's best set (the constant group) stays.
    data = expert_and_constant(5, 5, 0)
    solution = solve_auto(data, SearchSettings(l2=1e-3), model=WIDE_BOX)
    assert solution.weights.tolist() == [0.0] * 5 + [1.0] * 5
    assert solution.groups == ()


def test_the_covariance_floor_holds_on_degenerate_data() -> None:
    rng = np.random.default_rng(3)
    phi = np.c_[rng.uniform(-1, 1, size=(30, 2)), np.ones(30)]
    exact = StackedDemos(phi, phi @ TRUE_W, np.repeat(np.arange(3), 10), np.full(3, 10), 2)
    constant = StackedDemos(phi, np.full((30, 2), 0.5), exact.demo, exact.lengths, 2)
    for data in (exact, constant):
        fit = BOX.fit(data, np.full(3, 1 / 3), 1e-8)
        np.testing.assert_allclose(np.linalg.eigvalsh(fit.params.covariance), [1e-4, 1e-4])
        scores = BOX.demo_scores(data, fit.params)
        # Capped at log N(0; 0, 0.01² I) = -2 log(0.01 sqrt(2 pi)) per step.
        assert np.all(scores <= -2 * math.log(0.01 * math.sqrt(2 * math.pi)) + 1e-6)
        assert np.all(np.isfinite(scores))
    # One residual direction above the floor and one below: only the small one is raised.
    floored = BOX.floored(np.array([[0.04, 0.0], [0.0, 1e-8]]))
    np.testing.assert_allclose(floored, [[0.04, 0.0], [0.0, 1e-4]])


@pytest.mark.parametrize("bounds", ["clip", "squash"])
def test_the_density_is_a_density_of_the_action_on_the_box(bounds) -> None:
    model = GaussianModel(low=np.array([-2.0]), high=np.array([2.0]), bounds=bounds)
    params = GaussianParams(np.array([[0.3]]), np.array([[0.25]]))

    def density(a: float) -> float:
        data = StackedDemos(np.ones((1, 1)), np.array([[a]]), np.zeros(1, int), np.ones(1, int), 1)
        return float(np.exp(model.transition_log_likelihoods(data, params))[0])

    if bounds == "squash":
        edge = 2.0 * (1 - SQUASH_EDGE)
        mass = integrate.quad(density, -edge, edge, limit=200)[0]
        # Everything but the Gaussian's mass beyond atanh(1 - edge) = 3.8, about 1e-9 here.
        assert mass == pytest.approx(1.0, abs=1e-6)
    else:
        mass = integrate.quad(density, -2.0, 2.0, limit=200)[0]
        # The clip rule's density wastes the mass outside the box: on the
        # normalized box [-1, 1], N(0.3, 0.5²) holds Φ(1.4) − Φ(−2.6).
        assert mass == pytest.approx(stats.norm.cdf(1.4) - stats.norm.cdf(-2.6), abs=1e-8)
    assert model.chance(None) == pytest.approx(-math.log(4.0))


def test_squash_maps_back_and_forth() -> None:
    model = GaussianModel(low=np.array([-1.0, 0.0]), high=np.array([3.0, 0.5]), bounds="squash")
    actions = np.array([[0.2, 0.1], [2.9, 0.45]])
    y, _ = model.to_model_space(actions)
    np.testing.assert_allclose(model.to_actions(y), actions, atol=1e-12)
    at_bounds, _ = model.to_model_space(np.array([[-1.0, 0.5]]))
    np.testing.assert_allclose(
        at_bounds, [[-math.atanh(1 - SQUASH_EDGE), math.atanh(1 - SQUASH_EDGE)]]
    )


def test_bad_model_settings_are_refused() -> None:
    with pytest.raises(ValueError, match=re.escape("needs a bounded action box with high > low")):
        GaussianModel(low=np.array([-np.inf]), high=np.array([1.0]))
    with pytest.raises(ValueError, match=re.escape("bounds must be one of ('clip', 'squash')")):
        GaussianModel(low=np.array([-1.0]), high=np.array([1.0]), bounds="truncate")
    with pytest.raises(ValueError, match=re.escape("floor must lie in (0, 1), got 0.0")):
        GaussianModel(low=np.array([-1.0]), high=np.array([1.0]), floor=0.0)
