from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import torch

from harness.learners.policies import SoftmaxPolicy, Standardization, make_actor_critic

BOX = gym.spaces.Box(-5.0, 5.0, (3,))
ACTIONS = gym.spaces.Discrete(4)


def test_standardization_guards_constant_dimensions():
    obs = np.array([[1.0, 2.0, 7.0], [3.0, 2.0, 9.0]])
    st = Standardization.fit(obs, BOX)
    np.testing.assert_allclose(st.mean, [2.0, 2.0, 8.0])
    np.testing.assert_allclose(st.std, [1.0, 1.0, 1.0])  # the constant middle gets 1, not 0
    np.testing.assert_allclose(st(obs), [[-1.0, 0.0, -1.0], [1.0, 0.0, 1.0]])


def _policy() -> tuple[SoftmaxPolicy, torch.nn.Module, np.ndarray]:
    torch.manual_seed(0)
    obs = np.random.default_rng(0).normal(size=(16, 3)).astype(np.float32)
    st = Standardization.fit(obs, BOX)
    sb3 = make_actor_critic(BOX, ACTIONS, st, (100, 100))
    return SoftmaxPolicy.from_actor_critic(sb3, st, seed=1), sb3, obs


def test_numpy_policy_matches_the_sb3_actor():
    policy, sb3, obs = _policy()
    with torch.no_grad():
        expected = sb3.get_distribution(torch.as_tensor(obs)).distribution.probs.numpy()
    np.testing.assert_allclose(policy.action_probabilities(obs), expected, atol=1e-5)
    assert [w.shape for w, _ in policy.layers] == [(100, 3), (100, 100), (4, 100)]


def test_predict_follows_the_sb3_convention():
    policy, _, obs = _policy()
    actions, state = policy.predict(obs, deterministic=True)
    assert state is None and actions.shape == (16,)
    np.testing.assert_array_equal(actions, policy.action_probabilities(obs).argmax(axis=1))
    single, _ = policy.predict(obs[0], deterministic=True)
    assert np.ndim(single) == 0 and single == actions[0]


def test_sampling_is_seeded_and_follows_the_probabilities():
    policy, _, obs = _policy()
    batch = np.repeat(obs[:1], 20000, axis=0)
    a = SoftmaxPolicy(BOX, policy.standardization, policy.layers, seed=5).predict(batch)[0]
    b = SoftmaxPolicy(BOX, policy.standardization, policy.layers, seed=5).predict(batch)[0]
    np.testing.assert_array_equal(a, b)
    freq = np.bincount(a, minlength=4) / len(a)
    np.testing.assert_allclose(freq, policy.action_probabilities(obs[:1])[0], atol=0.015)


def test_policy_pickles_without_torch_state():
    policy, _, obs = _policy()
    clone = pickle.loads(pickle.dumps(policy))
    np.testing.assert_array_equal(
        clone.predict(obs, deterministic=True)[0], policy.predict(obs, deterministic=True)[0]
    )
    assert all(isinstance(w, np.ndarray) for w, _ in clone.layers)


def test_discrete_observations_predict_per_cell():
    space = gym.spaces.Discrete(5)
    st = Standardization.fit(np.array([0, 1, 2, 3, 4]), space)
    sb3 = make_actor_critic(space, ACTIONS, st, (8,))
    policy = SoftmaxPolicy.from_actor_critic(sb3, st, seed=0)
    actions, _ = policy.predict(np.array([0, 4, 4]), deterministic=True)
    assert actions.shape == (3,) and actions[1] == actions[2]
    assert np.ndim(policy.predict(np.int64(2), deterministic=True)[0]) == 0
