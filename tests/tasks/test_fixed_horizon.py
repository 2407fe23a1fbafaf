"""The fixed-horizon ``seals-*`` environments: length, absorbing state, experts, references."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from harness import plugins
from harness.cli import main
from harness.demos import generate
from harness.demos.files import load, save
from harness.demos.sampling import rollouts
from harness.envs import references

#: Each fixed-horizon environment, its horizon and its variable-horizon twin's Gymnasium id.
TWINS = {
    "seals-cartpole": (500, "CartPole-v1"),
    "seals-mountaincar": (200, "MountainCar-v0"),
    "seals-acrobot": (500, "Acrobot-v1"),
}


def _policies(spec):
    return {
        "random": references.UniformPolicy(spec.spaces[1], seed=3),
        "expert": spec.load_expert(seed=3),
    }


@pytest.mark.parametrize("name", sorted(TWINS))
@pytest.mark.parametrize("policy", ["random", "expert"])
def test_every_episode_lasts_the_horizon(name, policy) -> None:
    spec = plugins.get_env(name)
    horizon, _ = TWINS[name]
    assert (spec.horizon, spec.episode_end) == (horizon, "horizon")
    for t in rollouts(spec, _policies(spec)[policy], 3, seed=1):
        assert (len(t.acts), len(t.obs), t.terminal) == (horizon, horizon + 1, False)


def _twin_episode(gym_id: str, reset_seed: int, actions: np.ndarray) -> tuple[list, list]:
    """Replay ``actions`` in the variable-horizon twin until it ends."""
    env = gym.make(gym_id)
    obs, _ = env.reset(seed=reset_seed)
    observations, rewards = [obs], []
    for action in actions:
        obs, reward, terminated, truncated, _ = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    env.close()
    return observations, rewards


@pytest.mark.parametrize("name", ["seals-mountaincar", "seals-acrobot"])
def test_the_goal_is_absorbing_and_the_steps_before_it_are_the_twins(name) -> None:
    spec = plugins.get_env(name)
    horizon, gym_id = TWINS[name]
    demos = generate(spec, 2, seed=0)
    for t, reset_seed in zip(demos.trajectories, demos.episode_seeds, strict=True):
        observations, rewards = _twin_episode(gym_id, reset_seed, t.acts)
        k = len(rewards)
        assert k < horizon  # the expert reaches the goal, so an absorbing tail exists
        np.testing.assert_array_equal(t.obs[: k + 1], np.asarray(observations))
        np.testing.assert_array_equal(t.rews[:k], rewards)
        # After the goal: the last observation repeats and every reward is 0.
        np.testing.assert_array_equal(t.obs[k:], np.repeat(t.obs[k : k + 1], horizon + 1 - k, 0))
        np.testing.assert_array_equal(t.rews[k:], 0.0)


def test_cartpole_goes_on_after_the_pole_falls() -> None:
    spec = plugins.get_env("seals-cartpole")
    (t,) = rollouts(spec, references.UniformPolicy(spec.spaces[1], seed=0), 1, seed=0)
    fallen = np.abs(t.obs[1:, 2]) >= 12 * 2 * np.pi / 360
    # Reward 1 exactly while the cart is on track and the pole within 12 degrees.
    ok = (np.abs(t.obs[1:, 0]) < 2.4) & ~fallen
    np.testing.assert_array_equal(t.rews, ok.astype(float))
    assert fallen.any() and len(t.acts) == 500
    assert np.all(np.abs(t.obs[:, 2]) <= np.pi)


@pytest.mark.parametrize("name", sorted(TWINS))
def test_expert_demonstrations_generate_and_validate(name, tmp_path) -> None:
    spec = plugins.get_env(name)
    demos = generate(spec, 2, seed=4)
    loaded = load(save(demos, tmp_path / name), spec)
    assert loaded.env == name and len(loaded.trajectories) == 2
    for a, b in zip(demos.trajectories, loaded.trajectories, strict=True):
        np.testing.assert_array_equal(a.acts, b.acts)
    again = generate(spec, 2, seed=4)
    for a, b in zip(demos.trajectories, again.trajectories, strict=True):
        np.testing.assert_array_equal(a.obs, b.obs)


@pytest.mark.parametrize("name", sorted(TWINS))
def test_the_twins_trained_expert_is_reused(name) -> None:
    twin = TWINS[name][1].split("-")[0].lower()
    assert plugins.get_env(name).load_expert(0).model is plugins.get_env(twin).load_expert(0).model


@pytest.mark.parametrize("name", sorted(TWINS))
def test_reference_returns_normalize(name) -> None:
    ref = plugins.get_env(name).reference
    assert ref is not None and (ref.episodes, ref.seed) == (100, 0)
    assert ref.normalize(ref.random) == 0.0 and ref.normalize(ref.expert) == 1.0
    midpoint = (ref.random + ref.expert) / 2
    assert ref.normalize(midpoint) == pytest.approx(0.5)


@pytest.mark.parametrize("name", ["seals-mountaincar", "seals-acrobot"])
def test_absorbing_reward_zero_keeps_the_twins_expert_reference(name) -> None:
    twin = TWINS[name][1].split("-")[0].lower()
    ref, twin_ref = plugins.get_env(name).reference, plugins.get_env(twin).reference
    assert (ref.expert, ref.expert_std) == (twin_ref.expert, twin_ref.expert_std)


def test_list_shows_them(capsys) -> None:
    main(["list", "--json"])
    envs = {row["name"]: row for row in json.loads(capsys.readouterr().out)["envs"]}
    for name in TWINS:
        assert set(envs[name]["reference"]) >= {"random", "expert", "episodes", "seed"}
    main(["list"])
    out = capsys.readouterr().out
    assert all(name in out for name in TWINS)
