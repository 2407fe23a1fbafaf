from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
import torch
from imitation.data.types import Trajectory

from harness import plugins
from harness.learners.bcnd import BCND, EnsemblePolicy
from harness.learners.policies import SoftmaxPolicy, Standardization
from harness.learners.tanh_ensemble import TanhEnsemble, log_complement, torch_generator

GRID = plugins.get_env("gridworld")
SMALL = {"n_policies": 3, "n_batches": 150, "hidden_sizes": "[16, 16]"}


def test_bcnd_is_registered():
    assert plugins.learners.load("bcnd") is BCND
    assert "BCND" in BCND.description()


@pytest.fixture(scope="module")
def flipped_grid(grid_demos):
    """Ten greedy expert demonstrations and three with every action mapped a -> 3 - a."""
    flipped = [
        Trajectory(obs=t.obs, acts=3 - t.acts, infos=None, terminal=t.terminal)
        for t in grid_demos[:3]
    ]
    return [*grid_demos, *flipped]


def test_second_round_weights_are_the_first_ensembles_probabilities(flipped_grid):
    first = BCND({**SMALL, "n_rounds": 1}).fit(flipped_grid, GRID.task(), seed=0)
    two = BCND({**SMALL, "n_rounds": 2}).fit(flipped_grid, GRID.task(), seed=0)
    rounds = two.diagnostics["round_weights"]
    assert len(rounds) == 2
    np.testing.assert_array_equal(rounds[0], np.ones(len(flipped_grid)))
    # Independent computation: the first fit's NumPy ensemble on each demonstration.
    expected = [
        np.mean(first.policy.action_probabilities(t.obs[:-1])[np.arange(len(t.acts)), t.acts])
        for t in flipped_grid
    ]
    np.testing.assert_allclose(rounds[1], expected, rtol=1e-5)
    # The reported weight is the final ensemble's mean R, relative to the largest.
    np.testing.assert_allclose(first.diagnostics["final_weights"], expected, rtol=1e-5)
    np.testing.assert_allclose(first.weights, np.asarray(expected) / max(expected), rtol=1e-5)


def test_later_rounds_trust_the_flipped_demonstrations_less(flipped_grid):
    result = BCND({**SMALL, "n_rounds": 3}).fit(flipped_grid, GRID.task(), seed=0)
    assert result.weights[10:].max() < result.weights[:10].min()
    assert result.weights.max() == 1.0


def test_ensemble_policy_averages_its_members():
    space = GRID.spaces[0]
    identity = Standardization(np.zeros(25), np.ones(25))
    rng = np.random.default_rng(0)
    members = [
        SoftmaxPolicy(space, identity, [(rng.normal(size=(4, 25)), rng.normal(size=4))], 0)
        for _ in range(3)
    ]
    cells = np.arange(25)
    ensemble = EnsemblePolicy(space, members, seed=0)
    # One linear layer each; one-hot cells pick a column of the weight matrix.
    logits = [m.layers[0][0].T + m.layers[0][1] for m in members]
    expected = np.mean([np.exp(z) / np.exp(z).sum(axis=1, keepdims=True) for z in logits], 0)
    np.testing.assert_allclose(ensemble.action_probabilities(cells), expected, rtol=1e-12)
    np.testing.assert_array_equal(
        ensemble.predict(cells, deterministic=True)[0], expected.argmax(axis=1)
    )


def test_ensemble_members_copy_into_numpy_policies_exactly():
    net = TanhEnsemble(3, 5, (7, 6), 4, torch_generator(0))
    with torch.no_grad():  # non-zero biases, so that their layout is checked too
        for bias in net.biases:
            bias.normal_(generator=torch_generator(1))
    x = np.random.default_rng(0).normal(size=(9, 5))
    space = gym.spaces.Box(-np.inf, np.inf, (5,))
    identity = Standardization(np.zeros(5), np.ones(5))
    with torch.no_grad():
        torch_probs = torch.softmax(net(torch.as_tensor(x, dtype=torch.float32)), -1).numpy()
    for m in range(3):
        numpy_probs = SoftmaxPolicy(space, identity, net.member_layers(m), 0)
        np.testing.assert_allclose(
            numpy_probs.action_probabilities(x), torch_probs[m], rtol=1e-5, atol=1e-7
        )


def test_log_complement_is_the_log_of_the_other_actions_probability():
    log_probs = torch.log_softmax(torch.tensor([[0.0, 1.0, 2.0], [0.0, 0.0, 60.0]]), -1)
    ours = log_complement(log_probs.double())
    np.testing.assert_allclose(
        ours[0].numpy(), np.log(1 - np.exp(log_probs[0].double().numpy())), rtol=1e-6
    )
    # pi = 1 - 2e-60 rounds to 1, yet log(1 - pi) = log(2) - 60 stays exact.
    assert ours[1, 2].item() == pytest.approx(np.log(2) - 60, rel=1e-6)


def test_bcnd_rejects_zero_rounds():
    with pytest.raises(ValueError, match=re.escape("n_rounds must be >= 1, got 0.")):
        BCND({"n_rounds": "0"})


@pytest.fixture(scope="module")
def mirrored_pendulum():
    """Eight expert Pendulum demonstrations and two with every torque mirrored (a -> -a)."""
    from harness.demos import generate

    clean = list(generate(plugins.get_env("pendulum"), 8, seed=0).trajectories)
    mirrored = [
        Trajectory(obs=t.obs, acts=-t.acts, infos=None, terminal=t.terminal) for t in clean[:2]
    ]
    return [*clean, *mirrored]


def test_box_round_weights_are_the_first_ensembles_mean_density(mirrored_pendulum):
    from scipy.stats import norm

    task = plugins.get_env("pendulum").task()
    first = BCND({**SMALL, "n_rounds": 1}).fit(mirrored_pendulum, task, seed=0)
    two = BCND({**SMALL, "n_rounds": 2}).fit(mirrored_pendulum, task, seed=0)
    # Independent computation: each member's NumPy Gaussian density with SciPy,
    # the members' mean per pair, divided by its largest value over all pairs.
    members = first.policy.members
    densities = [
        np.mean(
            [
                norm.pdf(t.acts, m.mean_action(t.obs[:-1]), np.exp(m.log_std)).prod(axis=1)
                for m in members
            ],
            axis=0,
        )
        for t in mirrored_pendulum
    ]
    top = max(d.max() for d in densities)
    expected = [float(np.mean(d / top)) for d in densities]
    np.testing.assert_allclose(two.diagnostics["round_weights"][1], expected, rtol=1e-4)
    np.testing.assert_allclose(first.weights, np.asarray(expected) / max(expected), rtol=1e-4)


def test_box_rounds_trust_the_mirrored_demonstrations_less(mirrored_pendulum):
    task = plugins.get_env("pendulum").task()
    result = BCND({**SMALL, "n_rounds": 3}).fit(mirrored_pendulum, task, seed=0)
    assert result.weights[8:].max() < result.weights[:8].min()
    assert np.all((result.weights >= 0) & (result.weights <= 1)) and result.weights.max() == 1.0


def test_gaussian_ensemble_is_the_mixture_of_its_members():
    from harness.learners.bcnd import GaussianEnsemblePolicy
    from harness.learners.policies import GaussianPolicy

    obs_space = gym.spaces.Box(-np.inf, np.inf, (2,))
    act_space = gym.spaces.Box(-5.0, 5.0, (1,))
    identity = Standardization(np.zeros(2), np.ones(2))
    # One linear layer each: member m's mean is x[0] + 2 m, its std exp(m - 3).
    members = [
        GaussianPolicy(
            obs_space,
            act_space,
            identity,
            [(np.array([[1.0, 0.0]]), np.array([2.0 * m]))],
            np.array([m - 3.0]),
            0,
        )
        for m in range(3)
    ]
    mixture = GaussianEnsemblePolicy(act_space, members, seed=0)
    obs = np.tile([[0.5, 0.0]], (3000, 1))
    np.testing.assert_allclose(mixture.predict(obs[:2], deterministic=True)[0], [[2.5], [2.5]])
    draws = mixture.predict(obs)[0][:, 0]
    # Each draw lies near one member's mean (its std is at most e^-1); all three appear.
    nearest = np.abs(draws[:, None] - np.array([0.5, 2.5, 4.5])).argmin(axis=1)
    assert set(np.bincount(nearest, minlength=3) > 800) == {True}
    again = GaussianEnsemblePolicy(act_space, members, seed=0).predict(obs)[0][:, 0]
    np.testing.assert_array_equal(draws, again)
