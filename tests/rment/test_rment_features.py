"""The feature maps RM-ENT uses by default (harness.features)."""

from __future__ import annotations

import numpy as np

from harness.features import FourierFeatures, RBFFeatures


def test_rbf_activations_are_gaussians_around_a_grid_on_the_data_range() -> None:
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(300, 2)) * [0.5, 0.03] + [-0.5, 0.0]
    rbf = RBFFeatures(per_dim=4, width=1.5).fit(obs)
    phi = rbf.transform(obs[:7])
    assert phi.shape == (7, 17) and rbf.n_features == 17
    np.testing.assert_array_equal(phi[:, -1], 1.0)
    z = (obs - obs.mean(axis=0)) / obs.std(axis=0)
    axes = [np.linspace(z[:, i].min(), z[:, i].max(), 4) for i in range(2)]
    centres = np.array([(a, b) for a in axes[0] for b in axes[1]])
    sigma = 1.5 * (z.max(axis=0) - z.min(axis=0)) / 3
    expected = np.exp(-0.5 * (((z[:7, None, :] - centres[None]) / sigma) ** 2).sum(axis=-1))
    np.testing.assert_allclose(phi[:, :-1], expected, atol=1e-12)


def test_rbf_default_grid_is_15_by_15() -> None:
    obs = np.random.default_rng(1).normal(size=(50, 2))
    assert RBFFeatures().fit(obs).n_features == 15 * 15 + 1


def test_fourier_features_are_reproducible_from_their_seed() -> None:
    obs = np.random.default_rng(2).normal(size=(40, 6))
    first = FourierFeatures(n_components=8, seed=3).fit(obs).transform(obs)
    again = FourierFeatures(n_components=8, seed=3).fit(obs).transform(obs)
    other = FourierFeatures(n_components=8, seed=4).fit(obs).transform(obs)
    np.testing.assert_array_equal(first, again)
    assert not np.allclose(first, other)
    assert first.shape == (40, 9)


def test_coarsened_maps_are_smoother_members_of_the_same_family() -> None:
    assert RBFFeatures().coarsened() == RBFFeatures(per_dim=7, width=1.5)
    assert RBFFeatures(per_dim=3).coarsened() == RBFFeatures(per_dim=2, width=1.5)
    fourier = FourierFeatures()
    assert fourier.coarsened() is fourier


def test_linear_features_are_the_standardized_observation_and_a_bias() -> None:
    from harness.features import LinearFeatures

    obs = np.array([[1.0, 10.0], [3.0, 10.0], [5.0, 10.0]])
    linear = LinearFeatures().fit(obs)
    np.testing.assert_allclose(
        linear.transform(np.array([[3.0, 10.0], [7.0, 12.0]])),
        # std of (1, 3, 5) is sqrt(8/3); a constant dimension is left unscaled.
        [[0.0, 0.0, 1.0], [4 / np.sqrt(8 / 3), 2.0, 1.0]],
    )
    assert linear.n_features == 3 and LinearFeatures(bias=False).fit(obs).n_features == 2
    assert LinearFeatures().coarsened() == LinearFeatures()


def test_with_bias_appends_a_constant_and_keeps_a_data_free_map_unchanged() -> None:
    from harness.features import OneHotFeatures, WithBias

    cells = WithBias(OneHotFeatures(3))
    assert cells.fit(np.array([0, 2])) is cells  # nothing to fit: the same map
    np.testing.assert_array_equal(cells.transform(np.array([2, 0])), [[0, 0, 1, 1], [1, 0, 0, 1]])
    assert cells.n_features == 4 and cells.coarsened() is cells
    obs = np.array([[0.0], [1.0]])
    rbf = WithBias(RBFFeatures(per_dim=3)).fit(obs)
    np.testing.assert_array_equal(rbf.transform(obs)[:, :-1], RBFFeatures(per_dim=3).fit(obs)(obs))
    assert rbf.n_features == rbf.inner.n_features + 1 and np.all(rbf.transform(obs)[:, -1] == 1)
    assert WithBias(RBFFeatures()).coarsened() == WithBias(RBFFeatures(per_dim=7, width=1.5))


def test_the_grid_world_offers_its_cells_with_a_constant_first() -> None:
    from harness import plugins
    from harness.features import OneHotFeatures, WithBias
    from rment_plugin.choice import candidates

    task = plugins.get_env("gridworld").task()
    assert candidates(task, "auto") == {
        "task+bias": WithBias(OneHotFeatures(25)),
        "task": OneHotFeatures(25),
    }
    assert list(candidates(task, "task")) == ["task"]
