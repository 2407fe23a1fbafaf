from __future__ import annotations

import re

import numpy as np
import pytest
import torch
from imitation.data.types import Trajectory

from harness import plugins
from harness.learners.ileed import ILEED, demonstrator_ids, log_likelihood

GRID = plugins.get_env("gridworld")
SMALL = {"restarts": 2, "n_batches": 400, "hidden_sizes": "[32, 32]"}


def test_ileed_is_registered():
    assert plugins.learners.load("ileed") is ILEED
    assert "ILEED" in ILEED.description()


def test_log_likelihood_is_the_mixture_of_the_policy_and_the_other_actions():
    rng = np.random.default_rng(0)
    logits = rng.normal(size=(2, 5, 4))
    embedding, omega = rng.normal(size=(2, 5, 3)), rng.normal(size=(2, 5, 3))
    actions = rng.integers(4, size=(2, 5))
    ours, sigma = log_likelihood(*(torch.as_tensor(v) for v in (logits, embedding, omega, actions)))
    pi = np.exp(logits) / np.exp(logits).sum(axis=-1, keepdims=True)
    pi_a = np.take_along_axis(pi, actions[..., None], axis=-1)[..., 0]
    expected_sigma = 1 / (1 + np.exp(-(embedding * omega).sum(axis=-1)))
    expected = expected_sigma * pi_a + (1 - expected_sigma) * (1 - pi_a) / 3
    np.testing.assert_allclose(sigma.numpy(), expected_sigma, rtol=1e-12)
    np.testing.assert_allclose(ours.numpy(), np.log(expected), rtol=1e-12)


def _with_demonstrator(traj: Trajectory, name) -> Trajectory:
    infos = np.array([{"demonstrator": name} for _ in traj.acts])
    return Trajectory(obs=traj.obs, acts=traj.acts, infos=infos, terminal=traj.terminal)


def test_demonstrators_are_the_demonstrations_unless_the_infos_name_them(grid_demos):
    d = grid_demos
    assert demonstrator_ids(d[:3]) == (pytest.approx([0, 1, 2]), 3, False)
    named = [_with_demonstrator(d[0], "ann"), d[1], _with_demonstrator(d[2], "ann")]
    named += [_with_demonstrator(d[3], [1, 2]), _with_demonstrator(d[4], [1, 2])]
    of_demo, n, any_named = demonstrator_ids(named)
    assert of_demo.tolist() == [0, 1, 0, 2, 2] and n == 3 and any_named


@pytest.fixture(scope="module")
def expert_and_random(grid_demos):
    """The ten greedy expert demonstrations plus two with uniformly random actions."""
    rng = np.random.default_rng(0)
    noisy = [
        Trajectory(
            obs=t.obs, acts=rng.integers(4, size=len(t.acts)), infos=None, terminal=t.terminal
        )
        for t in grid_demos[:2]
    ]
    return [*grid_demos, *noisy]


def test_ileed_gives_random_actions_a_lower_mean_expertise(expert_and_random):
    result = ILEED(SMALL).fit(expert_and_random, GRID.task(), seed=0)
    expertise = np.asarray(result.diagnostics["mean_expertise"])
    np.testing.assert_array_equal(result.weights, expertise)
    assert expertise[10:].max() < expertise[:10].min()
    losses = result.diagnostics["restart_final_losses"]
    assert len(losses) == 2 and result.diagnostics["best_restart"] == int(np.argmin(losses))
    assert result.diagnostics["n_demonstrators"] == 12


def test_named_demonstrators_share_one_expertise(expert_and_random):
    demos = [_with_demonstrator(t, "noisy" if i >= 10 else "expert") for i, t in
             enumerate(expert_and_random)]  # fmt: skip
    result = ILEED(SMALL).fit(demos, GRID.task(), seed=0)
    d = result.diagnostics
    assert d["n_demonstrators"] == 2
    assert d["demonstrator_of_demo"] == [0] * 10 + [1] * 2
    expertise = np.asarray(d["mean_expertise"])
    assert expertise[10:].max() < expertise[:10].min()


def test_ileed_same_seed_same_policy(expert_and_random):
    cells = np.arange(25)
    fits = [ILEED(SMALL).fit(expert_and_random, GRID.task(), seed=s) for s in (3, 3, 4)]
    probs = [f.policy.action_probabilities(cells) for f in fits]
    np.testing.assert_array_equal(probs[0], probs[1])
    np.testing.assert_array_equal(fits[0].weights, fits[1].weights)
    assert not np.allclose(probs[0], probs[2])


def test_ileed_rejects_zero_restarts():
    with pytest.raises(ValueError, match=re.escape("restarts must be >= 1, got 0.")):
        ILEED({"restarts": "0"})
