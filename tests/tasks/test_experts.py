"""The trained experts: stored files, recipes, seeded sampling, training and the check."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from harness import plugins
from harness.cli import main
from harness.demos import generate
from harness.envs import expert_training, experts
from harness.envs.expert_training import RECIPES
from harness.envs.experts import BARS, ObsNormalization, SB3Expert


@pytest.mark.parametrize("name", sorted(RECIPES))
def test_stored_expert_matches_its_recipe_and_cleared_its_bar(name) -> None:
    record = experts.read_record(name)
    zip_path, _ = experts.expert_paths(name)
    # SAC and TQC zips also hold twin critics, their target copies and Adam's moments.
    off_policy = RECIPES[name].algo in ("sac", "tqc")
    assert zip_path.stat().st_size < (4_000_000 if off_policy else 400_000)
    assert record["recipe"] == dataclasses.asdict(RECIPES[name])
    assert record["evaluation"]["episodes"] == 100
    assert record["evaluation"]["greedy_mean"] >= BARS[name]
    assert (record["obs_normalization"] is not None) == RECIPES[name].normalize


def _action_probabilities(expert: SB3Expert, obs: np.ndarray) -> np.ndarray:
    import torch

    obs_tensor, _ = expert.model.policy.obs_to_tensor(expert.normalization(obs))
    with torch.no_grad():
        return expert.model.policy.get_distribution(obs_tensor).distribution.probs.numpy()


def test_sampling_is_seeded_and_follows_the_policy() -> None:
    spec = plugins.get_env("mountaincar")
    grid = np.array(
        [[x, v] for x in np.linspace(-1.2, 0.5, 18) for v in np.linspace(-0.07, 0.07, 15)],
        dtype=np.float32,
    )
    # The state where the expert is least sure of its action.
    state = grid[_action_probabilities(spec.load_expert(0), grid).max(axis=1).argmin()]
    probs = _action_probabilities(spec.load_expert(0), state[None])[0]
    assert probs.max() < 0.9
    obs = np.tile(state, (4000, 1))
    first = spec.load_expert(seed=3).predict(obs)[0]
    np.testing.assert_array_equal(first, spec.load_expert(seed=3).predict(obs)[0])
    assert not np.array_equal(first, spec.load_expert(seed=4).predict(obs)[0])
    frequencies = np.bincount(first, minlength=3) / len(first)
    np.testing.assert_allclose(frequencies, probs, atol=0.03)


@pytest.mark.parametrize("name", sorted(RECIPES))
def test_greedy_actions_are_stable_baselines3_s(name) -> None:
    spec = plugins.get_env(name)
    expert = spec.load_expert(0)
    obs = np.concatenate([t.obs for t in generate(spec, 2, seed=1).trajectories])
    model_obs = obs if expert.normalization is None else expert.normalization(obs)
    np.testing.assert_array_equal(
        expert.predict(obs, deterministic=True)[0],
        expert.model.predict(model_obs, deterministic=True)[0],
    )


def test_single_observation_gives_a_single_action() -> None:
    expert = plugins.get_env("cartpole").load_expert(seed=0)
    action, state = expert.predict(np.zeros(4, dtype=np.float32))
    assert np.asarray(action).shape == () and state is None


def test_obs_normalization_matches_vecnormalize() -> None:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    venv = VecNormalize(make_vec_env("MountainCar-v0", n_envs=1), clip_obs=2.0)
    venv.obs_rms.mean = np.array([-0.5, 0.0])
    venv.obs_rms.var = np.array([0.04, 1e-4])
    norm = ObsNormalization(venv.obs_rms.mean, venv.obs_rms.var, venv.clip_obs, venv.epsilon)
    obs = np.array([[-0.3, 0.01], [0.6, -0.07]], dtype=np.float32)
    np.testing.assert_allclose(norm(obs), venv.normalize_obs(obs), rtol=1e-6)
    np.testing.assert_array_equal(norm(obs)[1], [2.0, -2.0])
    restored = ObsNormalization.from_json(norm.to_json())
    np.testing.assert_array_equal(restored(obs), norm(obs))


def test_train_writes_a_loadable_expert_and_its_record(tmp_path) -> None:
    spec = plugins.get_env("acrobot")
    recipe = dataclasses.replace(RECIPES["acrobot"], n_timesteps=256, hyperparams={"n_steps": 128})
    record = expert_training.train(spec, recipe, folder=tmp_path, eval_episodes=1)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["acrobot.json", "acrobot.zip"]
    assert record["recipe"]["n_timesteps"] == 256 and record["torch_threads"] == 1
    assert len(record["obs_normalization"]["mean"]) == 6
    assert set(record["evaluation"]) == {
        "episodes",
        "seed",
        "greedy_mean",
        "greedy_std",
        "sampled_mean",
        "sampled_std",
    }
    expert = experts.load_trained("acrobot", 0, tmp_path)
    assert isinstance(expert, SB3Expert) and expert.normalization is not None


def test_missing_expert_says_how_to_train_it(tmp_path) -> None:
    message = (
        f"No trained expert for 'cartpole' in {tmp_path}; "
        "train one with `harness expert train cartpole`."
    )
    with pytest.raises(FileNotFoundError, match=re.escape(message)):
        experts.load_trained("cartpole", 0, tmp_path)


def test_check_passes_and_fails_against_the_bar(capsys, monkeypatch) -> None:
    assert main(["expert", "check", "--env", "gridworld"]) == 0
    assert "pass" in capsys.readouterr().out
    monkeypatch.setitem(experts.BARS, "gridworld", -7.0)
    assert main(["expert", "check", "--env", "gridworld"]) == 1
    captured = capsys.readouterr()
    assert "FAIL" in captured.out and "below the bar: gridworld" in captured.err


def test_check_side_by_side_prints_the_same_table(capsys) -> None:
    flags = ["expert", "check", "--env", "gridworld", "--env", "cartpole", "--episodes", "3"]
    assert main([*flags, "--workers", "1"]) == 0
    serial = capsys.readouterr().out
    assert main([*flags, "--workers", "2"]) == 0
    assert capsys.readouterr().out == serial
    assert "cartpole" in serial and "gridworld" in serial
