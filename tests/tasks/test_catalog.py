"""The built-in environment entries and their reference returns."""

from __future__ import annotations

import json

import numpy as np
import pytest

from harness import plugins
from harness.cli import main
from harness.demos import generate
from harness.envs import catalog, gridworld, references
from harness.features import FourierFeatures, OneHotFeatures, RBFFeatures

EXPECTED = {
    "gridworld": ("harness.envs.gridworld:harness/GridWorld-v0", 25, OneHotFeatures, "success"),
    "cartpole": ("CartPole-v1", 500, FourierFeatures, "failure"),
    "mountaincar": ("MountainCar-v0", 200, RBFFeatures, "success"),
    "acrobot": ("Acrobot-v1", 500, FourierFeatures, "success"),
    "lunarlander": ("LunarLander-v2", 1000, FourierFeatures, "success"),
    "seals-cartpole": ("seals:seals/CartPole-v0", 500, FourierFeatures, "horizon"),
    "seals-mountaincar": ("seals:seals/MountainCar-v0", 200, RBFFeatures, "horizon"),
    "seals-acrobot": (
        "harness.envs.fixed_horizon:harness/FixedHorizonAcrobot-v1",
        500,
        FourierFeatures,
        "horizon",
    ),
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_entry(name) -> None:
    spec = plugins.get_env(name)
    gym_id, horizon, features, episode_end = EXPECTED[name]
    assert (spec.gym_id, spec.horizon, spec.episode_end, spec.kind) == (
        gym_id,
        horizon,
        episode_end,
        "gymnasium",
    )
    assert type(spec.features) is features
    assert spec in catalog.BUILTIN
    env = spec.make_env()
    assert env.spec.max_episode_steps == horizon
    env.close()


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_reference_returns_are_stored(name) -> None:
    ref = plugins.get_env(name).reference
    assert ref is not None and ref.episodes >= 100 and ref.seed == 0
    assert ref.expert > ref.random
    assert ref.normalize(ref.random) == 0.0 and ref.normalize(ref.expert) == 1.0


def test_list_json_prints_every_reference(capsys) -> None:
    main(["list", "--json"])
    envs = {row["name"]: row for row in json.loads(capsys.readouterr().out)["envs"]}
    for name in EXPECTED:
        assert set(envs[name]["reference"]) >= {"random", "expert", "episodes", "seed"}


def test_gridworld_reference_is_reproduced_exactly() -> None:
    spec = plugins.get_env("gridworld")
    measured = references.measure(spec, episodes=spec.reference.episodes, seed=spec.reference.seed)
    assert measured == spec.reference
    assert measured.expert == -8.0 and measured.expert_std == 0.0


def test_gridworld_demos_take_only_optimal_actions() -> None:
    optimal = gridworld.optimal_actions()
    demos = generate(plugins.get_env("gridworld"), 20, seed=5)
    for t in demos.trajectories:
        assert optimal[t.obs[:-1], t.acts].all()
        assert (len(t.acts), t.obs[-1], t.terminal) == (8, gridworld.GOAL, True)
    # Sampling among optimal actions: not all 20 take the same route.
    assert len({tuple(t.acts) for t in demos.trajectories}) > 1


def test_uniform_policy_is_seeded_and_uniform() -> None:
    import gymnasium as gym

    draws = references.UniformPolicy(gym.spaces.Discrete(4), seed=1).predict(np.zeros((8000, 1)))[0]
    again = references.UniformPolicy(gym.spaces.Discrete(4), seed=1).predict(np.zeros((8000, 1)))[0]
    np.testing.assert_array_equal(draws, again)
    np.testing.assert_allclose(np.bincount(draws) / len(draws), 0.25, atol=0.02)
