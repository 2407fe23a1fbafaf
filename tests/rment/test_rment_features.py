"""The feature maps RM-ENT uses by default (harness.features)."""

from __future__ import annotations

import numpy as np

from harness.features import FourierFeatures, LinearFeatures, RBFFeatures, WithBias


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


def test_widened_fourier_features_approximate_a_kernel_that_many_times_wider() -> None:
    # Fitted on -1 and 1 the standardization is the identity; the features'
    # inner product estimates the Gaussian kernel exp(-d² / (2 ℓ²)) at d = 1.5.
    obs = np.array([[-1.0], [1.0]])
    points = np.array([[0.0], [1.5]])
    base = FourierFeatures(n_components=20000)
    for feature_map, length in ((base, 1.0), (base.widened(2.0), 2.0)):
        phi = feature_map.fit(obs).transform(points)[:, :-1]
        np.testing.assert_allclose(phi[0] @ phi[1], np.exp(-(1.5**2) / (2 * length**2)), atol=0.03)
    assert FourierFeatures(bandwidth=0.5, seed=3).widened(4.0) == FourierFeatures(
        bandwidth=2.0, seed=3
    )


def test_widened_rbf_features_keep_their_centres_and_scale_their_width() -> None:
    # Centres -1, 0, 1 (spacing 1); at 0 the activation of the centre at 1 is
    # exp(-0.5 (1 / σ)²) with σ = width × spacing.
    obs = np.array([[-1.0], [1.0]])
    base = RBFFeatures(per_dim=3).fit(obs).transform(np.array([[0.0]]))
    wide = RBFFeatures(per_dim=3).widened(2.0).fit(obs).transform(np.array([[0.0]]))
    np.testing.assert_allclose(base[0, :3], [np.exp(-0.5), 1.0, np.exp(-0.5)])
    np.testing.assert_allclose(wide[0, :3], [np.exp(-0.125), 1.0, np.exp(-0.125)])


def test_maps_without_a_kernel_length_are_their_own_widened_map() -> None:
    linear = LinearFeatures()
    assert linear.widened(2.0) is linear
    assert WithBias(linear).widened(2.0) == WithBias(linear)
    assert WithBias(FourierFeatures()).widened(2.0) == WithBias(FourierFeatures(bandwidth=2.0))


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
