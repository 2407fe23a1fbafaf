"""The exchange pass: swap-optimal solutions, checked against an independent Newton oracle.

The oracle shares no code with the solver: its own softmax likelihood, its
own damped Newton method, its own enumeration of M-subsets.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from rment_plugin.solver import Search, SearchSettings, TopM, solve_top_m

L2 = 1e-3


def newton_value(features, actions, demo, lengths, subset, l2=L2) -> float:
    """Minimum of the paper's inner problem for the demonstrations in ``subset`` (Newton)."""
    keep = np.isin(demo, subset)
    x, a = features[keep], actions[keep]
    v = 1.0 / (lengths[demo[keep]] * len(subset))
    n_actions = int(actions.max()) + 1
    k = x.shape[1]
    y = np.eye(n_actions)[a]
    theta = np.zeros(k * n_actions)

    def value(t):
        z = x @ t.reshape(k, n_actions)
        z = z - z.max(axis=1, keepdims=True)
        logp = z - np.log(np.exp(z).sum(axis=1, keepdims=True))
        return -(v * (logp * y).sum(axis=1)).sum() + 0.5 * l2 * t @ t, np.exp(logp)

    f, p = value(theta)
    for _ in range(100):
        grad = (x.T @ ((p - y) * v[:, None])).ravel() + l2 * theta
        # Hessian blocks sum_n v_n x_n x_n^T (diag p_n - p_n p_n^T), ordered as theta.
        curvature = np.einsum("na,ab->nab", p, np.eye(n_actions)) - np.einsum("na,nb->nab", p, p)
        hess = np.einsum("n,nk,nl,nab->kalb", v, x, x, curvature).reshape(len(theta), -1)
        hess += l2 * np.eye(len(theta))
        step = np.linalg.solve(hess, grad)
        t = 1.0
        while True:
            candidate = theta - t * step
            f_new, p_new = value(candidate)
            if f_new <= f - 1e-4 * t * (grad @ step) or t < 1e-10:
                break
            t *= 0.5
        done = f - f_new < 1e-14
        theta, f, p = candidate, f_new, p_new
        if done:
            break
    return float(f)


def oracle_optimum(data, m: int) -> float:
    args = (data.features, data.actions, data.demo, data.lengths)
    return min(
        newton_value(*args, np.array(s)) for s in itertools.combinations(range(data.n_demos), m)
    )


def _instances():
    """(seed, D, M) with D > the 4 starts and at most 1001 subsets for the oracle."""
    cases = []
    for seed in range(6):
        rng = np.random.default_rng(900 + seed)
        n_demos = int(rng.integers(11, 15))
        m = int(rng.choice([2, 3, n_demos - 3, n_demos - 2]))
        cases.append((seed, n_demos, m))
    return cases


@pytest.mark.parametrize(("seed", "n_demos", "m"), _instances())
def test_alternation_with_exchange_reaches_the_oracle_optimum(
    make_instance, seed, n_demos, m
) -> None:
    data = make_instance(np.random.default_rng(900 + seed), n_demos)
    settings = SearchSettings(l2=L2, exact_limit=0, restarts=4)
    solution = solve_top_m(data, m, settings, seed=seed)
    assert solution.method == "alternation" and solution.starts == 5 < n_demos
    assert solution.objective == pytest.approx(oracle_optimum(data, m), abs=1e-6)


def test_exchange_moves_off_a_planted_one_swap_fixed_point(make_instance) -> None:
    """A point where the top-M step repeats but one swap improves: the pass must leave it."""
    rng = np.random.default_rng(3)
    data = make_instance(rng, 8)
    step = TopM(4.0)
    search = Search(data, step, SearchSettings(l2=L2, exact_limit=0), seed=0)
    # Plant a fixed point of the alternation that is not swap-optimal: a vertex
    # whose own top-M step returns it, with an improving one-swap neighbour.
    planted = None
    for subset in itertools.combinations(range(8), 4):
        weights = np.zeros(8)
        weights[list(subset)] = 1.0
        fit = search.fit(weights, None)
        if not np.array_equal(search._select(fit), weights):
            continue
        better = [
            s for s in step.swaps(weights, np.zeros(8)) if search.fit(s, None).value < fit.value
        ]
        if better:
            planted = (fit.value, weights, fit)
            break
    assert planted is not None, "the instance must contain a non-swap-optimal fixed point"
    value, weights, _ = search._exchange(planted)
    assert value < planted[0] - 1e-9
    assert np.sum(weights != planted[1]) >= 2 and search._swaps >= 1
    # The result is swap-optimal: no exchange from it lowers the objective.
    final = search.fit(weights, None)
    for swapped in step.swaps(weights, np.zeros(8)):
        assert search.fit(swapped, None).value >= final.value - 1e-9


def test_swaps_put_the_worst_trusted_against_the_best_untrusted_first() -> None:
    weights = np.array([1.0, 1.0, 0.0, 0.0])
    scores = np.array([-1.0, -3.0, -2.0, -0.5])
    first = next(TopM(2.0).swaps(weights, scores))
    np.testing.assert_array_equal(first, [1.0, 0.0, 0.0, 1.0])
    assert len(list(TopM(2.0).swaps(weights, scores))) == 4
