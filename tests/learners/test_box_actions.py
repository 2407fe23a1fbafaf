"""The baselines on Box action spaces: BC's Gaussian, FEM and GTAL features, peers' errors."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
from imitation.data.types import Trajectory

from harness import plugins
from harness.demos import rollouts
from harness.learners.apprenticeship import FEM, GTAL
from harness.learners.bc import BC
from harness.learners.bcnd import BCND
from harness.learners.ileed import ILEED
from harness.learners.linear_cost import BoxLinearCostFeatures
from harness.learners.policies import GaussianPolicy, Standardization
from harness.learners.rpil import RPIL
from harness.learners.transitions import demo_transitions, require_supported_spaces
from harness.task import Task

#: The constructed task's linear expert: a = clip(W s, -2, 2).
W = np.array([[0.5, -0.8, 0.1]])


def _box_task(env_step_budget: int = 0) -> Task:
    return Task(
        env="linear-box",
        observation_space=gym.spaces.Box(-1.0, 1.0, (3,), np.float32),
        action_space=gym.spaces.Box(-2.0, 2.0, (1,), np.float32),
        horizon=50,
        features=None,
        env_step_budget=env_step_budget,
        make_env=lambda: None,
    )


def _linear_demos(n: int = 5, steps: int = 50, seed: int = 0) -> list[Trajectory]:
    rng = np.random.default_rng(seed)
    demos = []
    for _ in range(n):
        obs = rng.uniform(-1, 1, (steps + 1, 3)).astype(np.float32)
        acts = np.clip(obs[:-1] @ W.T, -2, 2).astype(np.float32)
        demos.append(Trajectory(obs=obs, acts=acts, infos=None, terminal=True))
    return demos


@pytest.fixture(scope="module")
def linear_bc():
    return BC({"n_batches": 2001}).fit(_linear_demos(), _box_task(), seed=0)


def test_bc_fits_a_gaussian_that_reproduces_a_linear_expert(linear_bc) -> None:
    policy = linear_bc.policy
    assert isinstance(policy, GaussianPolicy)
    states = np.random.default_rng(9).uniform(-0.9, 0.9, (200, 3)).astype(np.float32)
    greedy = policy.predict(states, deterministic=True)[0]
    assert greedy.shape == (200, 1) and greedy.dtype == np.float32
    np.testing.assert_allclose(greedy, states @ W.T, atol=0.05)
    # The expert is deterministic, so the fitted deviation shrinks well below SB3's initial 1.
    assert float(np.exp(policy.log_std[0])) < 0.3
    curve = linear_bc.diagnostics["learning_curve"]
    assert set(curve) == {"batches", "log_likelihood", "mean_squared_error"}
    assert curve["mean_squared_error"][-1] < 1e-3 < curve["mean_squared_error"][0]


def test_bc_on_box_actions_is_deterministic_by_seed(linear_bc) -> None:
    again = BC({"n_batches": 2001}).fit(_linear_demos(), _box_task(), seed=0).policy
    states = np.random.default_rng(1).uniform(-1, 1, (20, 3))
    np.testing.assert_array_equal(again.mean_action(states), linear_bc.policy.mean_action(states))
    np.testing.assert_array_equal(again.log_std, linear_bc.policy.log_std)


def test_gaussian_policy_clips_its_mean_and_samples_from_its_own_seed() -> None:
    space = gym.spaces.Box(np.array([-1.0, 0.0]), np.array([1.0, 4.0]), dtype=np.float32)
    standardization = Standardization(np.array([1.0]), np.array([2.0]))
    # One linear layer: mean = [3 z, z + 1] with z = (s - 1) / 2.
    layers = [(np.array([[3.0], [1.0]]), np.array([0.0, 1.0]))]
    log_std = np.log([0.5, 0.1])
    policy = GaussianPolicy(
        gym.spaces.Box(-10, 10, (1,)), space, standardization, layers, log_std, seed=4
    )
    obs = np.array([[1.0], [2.0], [-5.0]])
    # z = 0, 0.5, -3: means [0, 1], [1.5, 1.5], [-9, -2]; clipped to the box.
    np.testing.assert_array_equal(
        policy.predict(obs, deterministic=True)[0],
        np.array([[0.0, 1.0], [1.0, 1.5], [-1.0, 0.0]], dtype=np.float32),
    )
    noise = np.random.default_rng(4).standard_normal((3, 2)) * [0.5, 0.1]
    expected = np.clip(np.array([[0.0, 1.0], [1.5, 1.5], [-9.0, -2.0]]) + noise, [-1, 0], [1, 4])
    np.testing.assert_allclose(policy.predict(obs)[0], expected, rtol=1e-6)


def test_box_cost_features_cross_the_state_block_with_scaled_action_terms() -> None:
    features = BoxLinearCostFeatures(
        gym.spaces.Box(-10, 10, (2,)),
        Standardization(np.zeros(2), np.ones(2)),
        gym.spaces.Box(np.array([-1.0, 0.0]), np.array([1.0, 4.0]), dtype=np.float32),
    )
    # s = (1, 2): block [1, 2, 1e-4, 4e-4]; a = (0.5, 3) scales to u = (0.5, 0.5),
    # action terms [1, u1, u1², u2, u2²] = [1, .5, .25, .5, .25].
    phi = features(np.array([[1.0, 2.0]]), np.array([[0.5, 3.0]]))
    terms = [1.0, 0.5, 0.25, 0.5, 0.25]
    expected = [b * t for b in (1.0, 2.0, 1e-4, 4e-4) for t in terms] + [1.0]
    assert features.dim == 4 * 5 + 1
    np.testing.assert_allclose(phi, [expected], rtol=1e-12)
    # An on-policy sample outside the box is the clipped action the environment played.
    np.testing.assert_array_equal(
        features(np.array([[1.0, 2.0]]), np.array([[7.0, -3.0]])),
        features(np.array([[1.0, 2.0]]), np.array([[1.0, 0.0]])),
    )


@pytest.mark.parametrize("learner", [FEM, GTAL])
def test_fem_and_gtal_learn_a_gaussian_on_pendulum(learner) -> None:
    spec = plugins.get_env("pendulum")
    demos = _pendulum_demos()
    result = learner({"steps_per_iteration": 400, "n_envs": 2}).fit(
        demos, spec.task(env_step_budget=800), seed=0
    )
    assert isinstance(result.policy, GaussianPolicy)
    assert result.env_steps == 800
    # (cos, sin, velocity): a block of 6, times [1, u, u²], plus the constant.
    assert result.diagnostics["feature_dim"] == 6 * 3 + 1
    actions = result.policy.predict(demos[0].obs, deterministic=False)[0]
    assert actions.shape == (len(demos[0].obs), 1)
    assert np.all((actions >= -2.0) & (actions <= 2.0))


def _pendulum_demos() -> list[Trajectory]:
    class Proportional:
        def predict(self, observation, state=None, episode_start=None, deterministic=False):
            obs = np.asarray(observation).reshape(-1, 3)
            return np.clip(-2.0 * obs[:, 1:2] - 0.5 * obs[:, 2:3], -2, 2), state

    return rollouts(plugins.get_env("pendulum"), Proportional(), 2, seed=0)


@pytest.mark.parametrize(("learner", "name"), [(RPIL, "R-PIL"), (ILEED, "ILEED")])
def test_discrete_only_peers_name_themselves_and_the_box(learner, name) -> None:
    message = (
        f"{name} needs a Discrete action space starting at 0 (a softmax policy); "
        "task 'linear-box' has Box(-2.0, 2.0, (1,), float32)."
    )
    with pytest.raises(ValueError, match=re.escape(message)):
        learner().fit(_linear_demos(1, 5), _box_task(), seed=0)


def test_bcnd_fits_a_gaussian_mixture_on_box_actions() -> None:
    result = BCND({"n_policies": 2, "n_rounds": 2, "n_batches": 20}).fit(
        _linear_demos(2, 5), _box_task(), seed=0
    )
    actions = result.policy.predict(np.zeros((4, 3)), deterministic=True)[0]
    assert actions.shape == (4, 1) and np.all(np.abs(actions) <= 2.0)
    assert result.weights.shape == (2,) and result.weights.max() == 1.0


def test_box_transitions_are_float_rows_and_out_of_bounds_actions_are_named() -> None:
    demos = _linear_demos(2, 4)
    obs, acts = demo_transitions(demos, _box_task(), subsample=1, rng=np.random.default_rng(0))
    assert obs.shape == (8, 3) and acts.shape == (8, 1) and acts.dtype == np.float32
    bad = Trajectory(obs=np.zeros((3, 3)), acts=np.array([[0.0], [2.5]]), infos=None, terminal=True)
    with pytest.raises(
        ValueError, match=re.escape("demonstration 1: acts[1] = [2.5] is not an action")
    ):
        demo_transitions([demos[0], bad], _box_task(), subsample=1, rng=np.random.default_rng(0))


def test_box_support_needs_a_flat_bounded_box() -> None:
    assert require_supported_spaces(_box_task(), "BC", box_actions=True) == 1
    unbounded = Task(
        **{**_box_task().__dict__, "action_space": gym.spaces.Box(-np.inf, np.inf, (2,))}
    )
    with pytest.raises(ValueError, match=re.escape("BC needs a flat Box action space")):
        require_supported_spaces(unbounded, "BC", box_actions=True)


#: pi(a | s) for grid states 0, 12 and 24, rounded to 6 places, measured with
#: main's code at b0506f9 (before Box support) by the same fits as below.
DISCRETE_BEFORE = {
    "BC": [
        [1e-05, 0.995334, 0.002326, 0.00233],
        [0.205118, 0.432631, 0.180659, 0.181593],
        [0.24378, 0.423862, 0.166156, 0.166202],
    ],
    "FEM": [
        [0.2046, 0.296589, 0.248492, 0.250319],
        [0.237039, 0.359062, 0.253702, 0.150197],
        [0.196428, 0.359156, 0.294447, 0.149969],
    ],
    "GTAL": [
        [0.246083, 0.265067, 0.258693, 0.230156],
        [0.238379, 0.397579, 0.225854, 0.138188],
        [0.228942, 0.355997, 0.263888, 0.151172],
    ],
}


def test_discrete_fits_are_unchanged_by_box_support(grid_demos) -> None:
    task = plugins.get_env("gridworld").task(env_step_budget=2000)
    fits = {
        "BC": BC({"n_batches": 201}),
        "FEM": FEM({"steps_per_iteration": 500, "n_envs": 2}),
        "GTAL": GTAL({"steps_per_iteration": 500, "n_envs": 2}),
    }
    for name, learner in fits.items():
        policy = learner.fit(grid_demos, task, seed=3).policy
        probabilities = policy.action_probabilities(np.array([0, 12, 24])).round(6)
        np.testing.assert_allclose(probabilities, DISCRETE_BEFORE[name], atol=1e-6, err_msg=name)
