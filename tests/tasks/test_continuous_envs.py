"""The Box-action environments: catalog entries, seeded SAC and PPO experts, resumable training."""

from __future__ import annotations

import dataclasses
import functools
import json

import gymnasium as gym
import numpy as np
import pytest

from harness import plugins
from harness.demos import generate
from harness.envs import expert_checkpoints, expert_training, experts
from harness.envs.expert_training import RECIPES, UNFINISHED
from harness.features import FourierFeatures, RBFFeatures

EXPECTED = {
    "pendulum": ("Pendulum-v1", 200, FourierFeatures, "horizon", {}),
    "mountaincar-continuous": ("MountainCarContinuous-v0", 999, RBFFeatures, "success", {}),
    "lunarlander-continuous": (
        "LunarLander-v2",
        1000,
        FourierFeatures,
        "success",
        {"continuous": True},
    ),
    "hopper": ("Hopper-v4", 1000, FourierFeatures, "failure", {}),
}

#: The committed Box-action experts.
TRAINED = sorted(name for name in EXPECTED if name in RECIPES)

#: Those whose policy samples its actions (ARS's linear policy has no noise).
STOCHASTIC = [name for name in TRAINED if RECIPES[name].algo != "ars"]

#: CI-fast check of the greedy expert: (episodes, least mean return). Looser than
#: the 100-episode bars of `harness expert check` (BARS), which few episodes can miss.
FAST_BOUNDS = {
    "pendulum": (5, -250.0),
    "mountaincar-continuous": (3, 80.0),
    "lunarlander-continuous": (5, 100.0),
    "hopper": (3, 2000.0),
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_entry(name) -> None:
    spec = plugins.get_env(name)
    gym_id, horizon, features, episode_end, make_kwargs = EXPECTED[name]
    assert (spec.gym_id, spec.horizon, spec.episode_end, dict(spec.make_kwargs)) == (
        gym_id,
        horizon,
        episode_end,
        make_kwargs,
    )
    assert type(spec.features) is features
    env = spec.make_env()
    try:
        assert env.spec.max_episode_steps == horizon
        assert isinstance(env.action_space, gym.spaces.Box)
        assert env.action_space.is_bounded("both")
    finally:
        env.close()


def test_every_box_environment_has_a_recipe() -> None:
    assert set(EXPECTED) <= set(RECIPES) | set(UNFINISHED)
    assert not set(RECIPES) & set(UNFINISHED)


@pytest.mark.parametrize("name", TRAINED)
def test_expert_demonstrations_are_deterministic_by_seed(name) -> None:
    spec = plugins.get_env(name)
    first = generate(spec, 2, seed=5).trajectories
    again = generate(spec, 2, seed=5).trajectories
    other = generate(spec, 2, seed=6).trajectories
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a.obs, b.obs)
        np.testing.assert_array_equal(a.acts, b.acts)
    assert not np.array_equal(first[0].acts, other[0].acts)
    space = spec.spaces[1]
    for traj in first:
        assert traj.acts.shape == (len(traj.obs) - 1, *space.shape)
        assert np.all((traj.acts >= space.low) & (traj.acts <= space.high))
    if spec.episode_end == "horizon":
        assert {len(t.acts) for t in first} == {spec.horizon}


def test_a_greedy_demonstrator_demonstrates_its_greedy_actions() -> None:
    spec = plugins.get_env("lunarlander-continuous")
    assert spec.greedy_demonstrations
    demo = generate(spec, 1, seed=2)
    traj = demo.trajectories[0]
    expert = spec.load_expert(0)
    greedy = expert.predict(traj.obs[:-1], deterministic=True)[0]
    # One batch against one observation at a time: float32 rounding differs.
    np.testing.assert_allclose(traj.acts, greedy, atol=1e-5)
    assert demo.info["deterministic"] is True
    sampled = generate(spec, 1, seed=2, deterministic=False)
    assert sampled.info["deterministic"] is False
    assert not np.array_equal(sampled.trajectories[0].acts[:5], traj.acts[:5])


def _reference_samples(name: str, obs: np.ndarray) -> np.ndarray:
    """Draw actions for ``obs`` with a fresh copy of the agent's own torch sampling (the oracle)."""
    import torch

    record = experts.read_record(name)
    algo = record["recipe"]["algo"]
    custom = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": 0.0}
    model = experts.algorithm_class(algo).load(
        experts.expert_paths(name)[0], device="cpu", custom_objects=custom
    )
    if record["obs_normalization"] is not None:
        stats = record["obs_normalization"]
        mean, var = np.asarray(stats["mean"]), np.asarray(stats["var"])
        obs = np.clip((obs - mean) / np.sqrt(var + stats["epsilon"]), -stats["clip"], stats["clip"])
    batch = torch.as_tensor(obs, dtype=torch.float32)
    with torch.no_grad(), torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        if algo in ("sac", "tqc"):
            actor = model.actor
            mean, log_std, kwargs = actor.get_action_dist_params(batch)
            if actor.use_sde:
                # One exploration matrix per row: independent draws, as the expert samples.
                actor.action_dist.sample_weights(log_std, batch_size=len(obs))
            scaled = actor.action_dist.proba_distribution(mean, log_std, **kwargs).sample()
            return model.policy.unscale_action(scaled.numpy())
        policy = model.policy
        if policy.use_sde:
            policy.action_dist.sample_weights(policy.log_std, batch_size=len(obs))
        actions = policy.get_distribution(batch).sample().numpy()
        return np.clip(actions, model.action_space.low, model.action_space.high)


@pytest.mark.parametrize("name", [name for name in TRAINED if name not in STOCHASTIC])
def test_a_noise_free_expert_samples_its_greedy_action(name) -> None:
    spec = plugins.get_env(name)
    obs = generate(spec, 1, seed=0).trajectories[0].obs[:50]
    sampled = spec.load_expert(seed=3).predict(obs)[0]
    greedy = spec.load_expert(seed=4).predict(obs, deterministic=True)[0]
    np.testing.assert_array_equal(sampled, greedy)
    assert np.ptp(sampled, axis=0).min() > 0  # the actions do depend on the state


@pytest.mark.parametrize("name", STOCHASTIC)
def test_sampled_actions_follow_the_agents_own_distribution(name) -> None:
    spec = plugins.get_env(name)
    expert = spec.load_expert(seed=3)
    state = generate(spec, 1, seed=0).trajectories[0].obs[10]
    obs = np.tile(state, (4000, 1))
    sampled = expert.predict(obs)[0]
    np.testing.assert_array_equal(sampled, spec.load_expert(seed=3).predict(obs)[0])
    assert not np.array_equal(sampled, spec.load_expert(seed=4).predict(obs)[0])
    reference = _reference_samples(name, obs)
    assert reference.std(axis=0).min() > 0  # the oracle draws afresh per row
    np.testing.assert_allclose(sampled.mean(axis=0), reference.mean(axis=0), atol=0.05)
    np.testing.assert_allclose(sampled.std(axis=0), reference.std(axis=0), rtol=0.1, atol=0.01)


@pytest.mark.parametrize("name", TRAINED)
def test_greedy_expert_passes_a_fast_bound(name) -> None:
    spec = plugins.get_env(name)
    episodes, bound = FAST_BOUNDS[name]
    returns = spec.evaluate(spec.load_expert(0), episodes=episodes, seed=0).returns
    assert float(returns.mean()) >= bound


@pytest.mark.parametrize("name", TRAINED)
def test_references_are_stored(name) -> None:
    ref = plugins.get_env(name).reference
    assert ref is not None and ref.episodes == 100 and ref.seed == 0
    assert ref.expert >= experts.BARS[name] > ref.random


def _tiny_recipe() -> expert_training.Recipe:
    return dataclasses.replace(
        expert_training.recipe_of("pendulum"),
        n_timesteps=300,
        hyperparams={
            "learning_rate": 1e-3,
            "learning_starts": 50,
            "policy_kwargs": {"net_arch": [8]},
        },
    )


def test_chunked_training_stops_resumes_and_writes_the_expert(tmp_path) -> None:
    spec = plugins.get_env("pendulum")
    checkpoint = tmp_path / "checkpoint"
    train = functools.partial(
        expert_training.train,
        spec,
        _tiny_recipe(),
        folder=tmp_path,
        eval_episodes=1,
        checkpoint=checkpoint,
        checkpoint_every=100,
    )
    stopped = train(stop_at=200)
    assert stopped is None and not (tmp_path / "pendulum.zip").exists()
    paths = expert_checkpoints.CheckpointPaths.of(checkpoint / "pendulum", "pendulum")
    progress = json.loads(paths.progress.read_text())
    # Each chunk's stopping step is not stored (its successor was never seen).
    assert (progress["num_timesteps"], progress["buffer_pos"]) == (200, 198)
    record = train()
    assert record is not None and record["checkpoint_every"] == 100
    assert json.loads(paths.progress.read_text())["num_timesteps"] == 300
    assert experts.load_trained("pendulum", 0, tmp_path).model.num_timesteps == 300


def test_checkpoint_buffer_round_trips_exactly(tmp_path) -> None:
    from stable_baselines3 import SAC

    spec = plugins.get_env("pendulum")
    model = SAC(
        "MlpPolicy",
        spec.make_env(),
        buffer_size=500,
        learning_starts=200,
        seed=0,
        policy_kwargs={"net_arch": [8]},
    )
    model.learn(150)
    paths = expert_checkpoints.CheckpointPaths.of(tmp_path, "pendulum")
    expert_checkpoints.save(model, paths, seconds=1.5)
    fresh = SAC(
        "MlpPolicy", spec.make_env(), buffer_size=500, seed=1, policy_kwargs={"net_arch": [8]}
    )
    progress = expert_checkpoints.restore(fresh, paths)
    assert progress == {
        "num_timesteps": 150,
        "train_seconds": 1.5,
        "buffer_pos": 150,
        "buffer_full": False,
    }
    for name in ("observations", "next_observations", "actions", "rewards", "dones"):
        np.testing.assert_array_equal(
            getattr(fresh.replay_buffer, name), getattr(model.replay_buffer, name)
        )


def test_ars_trains_in_chunks_and_keeps_its_normalization(tmp_path) -> None:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    spec = plugins.get_env("hopper")
    base = expert_training.recipe_of("hopper")
    recipe = dataclasses.replace(
        base, n_timesteps=2_000, hyperparams={**base.hyperparams, "n_delta": 2, "n_top": 1}
    )
    checkpoint = tmp_path / "checkpoint"
    train = functools.partial(
        expert_training.train,
        spec,
        recipe,
        folder=tmp_path,
        eval_episodes=1,
        checkpoint=checkpoint,
        checkpoint_every=500,
    )
    assert train(stop_at=800) is None
    paths = expert_checkpoints.CheckpointPaths.of(checkpoint / "hopper", "hopper")
    done = json.loads(paths.progress.read_text())["num_timesteps"]
    # A chunk ends after the ARS update (2 * n_delta episodes) that reaches it.
    assert 800 <= done < 2_000 and not paths.buffer.exists()
    venv = VecNormalize(make_vec_env(spec.make_env, n_envs=1), norm_reward=False)
    expert_checkpoints.restore(experts.algorithm_class("ars").load(paths.model), paths, venv)
    with np.load(paths.normalization, allow_pickle=False) as stats:
        np.testing.assert_array_equal(venv.obs_rms.mean, stats["obs_rms.mean"])
        assert venv.obs_rms.count == float(stats["obs_rms.count"]) > done / 2
    record = train()
    assert record is not None and record["policy"] == "LinearPolicy"
    assert record["recipe"]["normalize_reward"] is False
    expert = experts.load_trained("hopper", 0, tmp_path)
    assert expert.model.num_timesteps >= 2_000
    obs = np.zeros((3, 11))
    # The linear policy has no noise: sampled actions are the greedy ones.
    greedy = expert.predict(obs, deterministic=True)[0]
    np.testing.assert_array_equal(expert.predict(obs)[0], greedy)


def test_stop_at_needs_a_checkpoint() -> None:
    with pytest.raises(ValueError, match="stop_at needs a checkpoint folder"):
        expert_training.train(plugins.get_env("pendulum"), _tiny_recipe(), stop_at=100)
