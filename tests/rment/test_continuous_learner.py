"""RM-ENT as a learner on a Box action space: a synthetic linear-Gaussian task.

The demonstrations are built here from arrays: states uniform in [-1, 1]²,
actions ``a = Wᵀ [s, 1] + L z`` inside the action box [-1, 1]², and the
planted corrupted demonstrations mirror their actions (``a -> -a``). The
learner's linear feature map standardizes the states, so the mean map it
learns is the true one re-expressed in standardized coordinates; its greedy
actions are compared with the true mean instead.
"""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
from imitation.data.types import Trajectory

from harness.options import OptionError
from harness.task import Task
from rment_plugin.learner import RMENT
from rment_plugin.policy import GaussianPolicy

TRUE_W = np.array([[0.3, -0.2], [0.1, 0.4], [-0.2, 0.1]])
TRUE_L = np.array([[0.10, 0.0], [0.05, 0.08]])
T = 150


def _task() -> Task:
    return Task(
        env="linear-gaussian",
        observation_space=gym.spaces.Box(-1, 1, (2,), np.float32),
        action_space=gym.spaces.Box(-1, 1, (2,), np.float32),
        horizon=T,
        features=None,
        env_step_budget=0,
        make_env=lambda: None,
    )


def _demos(n_clean: int, n_mirrored: int, seed: int) -> list[Trajectory]:
    rng = np.random.default_rng(seed)
    demos = []
    for d in range(n_clean + n_mirrored):
        obs = rng.uniform(-1, 1, size=(T + 1, 2)).astype(np.float32)
        mean = np.c_[obs[:T], np.ones(T)] @ TRUE_W
        acts = (mean + rng.standard_normal((T, 2)) @ TRUE_L.T).astype(np.float32)
        if d >= n_clean:
            acts = -acts
        demos.append(Trajectory(obs=obs, acts=acts, infos=None, terminal=False))
    return demos


@pytest.mark.parametrize("bounds", ["clip", "squash"])
@pytest.mark.parametrize("m", ["auto", 7, "crossfit"])
def test_mirrored_demonstrations_get_weight_zero_and_the_mean_is_learned(bounds, m) -> None:
    demos = _demos(7, 3, seed=0)
    options = {"M": "auto", "trust": "crossfit"} if m == "crossfit" else {"M": m}
    result = RMENT({**options, "bounds": bounds}).fit(demos, _task(), seed=0)
    np.testing.assert_allclose(result.weights, [1 / 7] * 7 + [0.0] * 3, atol=1e-12)
    assert result.diagnostics["M"] == 7 and result.diagnostics["bounds"] == bounds
    if m == "auto":  # trust="auto", the default: the in-sample rule on Box actions
        assert result.diagnostics["trust"] == "in-sample"
    policy = result.policy
    assert isinstance(policy, GaussianPolicy)
    probe = np.random.default_rng(5).uniform(-0.9, 0.9, size=(200, 2)).astype(np.float32)
    greedy, _ = policy.predict(probe, deterministic=True)
    # Oracle: least squares of the clean actions (atanh of them for squash) on [s, 1],
    # by NumPy alone; the learner's standardized map is an affine change of it.
    clean = demos[:7]
    design = np.concatenate([np.c_[t.obs[:T], np.ones(T)] for t in clean]).astype(np.float64)
    target = np.concatenate([t.acts for t in clean]).astype(np.float64)
    if bounds == "squash":
        target = np.arctanh(target)
    coef = np.linalg.lstsq(design, target, rcond=None)[0]
    expected = np.c_[probe, np.ones(200)] @ coef
    if bounds == "squash":
        expected = np.tanh(expected)
    np.testing.assert_allclose(greedy, expected, atol=1e-4)
    assert greedy.dtype == np.float32
    if bounds == "clip":
        # 1050 clean transitions: the mean's standard error is about
        # 0.1 / sqrt(1050 / 3) = 0.005, so within 4 of them of the truth.
        np.testing.assert_allclose(greedy, np.c_[probe, np.ones(200)] @ TRUE_W, atol=0.02)


def test_greedy_is_the_clipped_mean_and_samples_stay_in_the_box() -> None:
    result = RMENT({"M": 7}).fit(_demos(7, 3, seed=1), _task(), seed=0)
    policy = result.policy
    far = np.array([[30.0, -30.0]], np.float32)  # the linear mean leaves the box here
    mean = policy.features.transform(far) @ policy.params.mean_map
    assert np.abs(mean).max() > 1
    np.testing.assert_array_equal(policy.predict(far, deterministic=True)[0], np.clip(mean, -1, 1))
    draws = np.concatenate([policy.predict(far)[0] for _ in range(50)])
    assert draws.min() >= -1 and draws.max() <= 1
    # The same seed gives the same weights, parameters and sampled actions.
    first, second = (RMENT({"M": 7}).fit(_demos(7, 3, seed=1), _task(), seed=3) for _ in range(2))
    probe = np.zeros((20, 2), np.float32)
    np.testing.assert_array_equal(first.policy.predict(probe)[0], second.policy.predict(probe)[0])
    np.testing.assert_array_equal(first.policy.params.mean_map, second.policy.params.mean_map)
    # The fitted covariance is the clean residual covariance, in normalized units (h = 1 here).
    np.testing.assert_allclose(result.diagnostics["covariance"], TRUE_L @ TRUE_L.T, atol=2e-3)


def test_box_options_are_checked() -> None:
    with pytest.raises(OptionError, match=re.escape("option 'bounds' must be one of clip, squash")):
        RMENT({"bounds": "truncate"})
    with pytest.raises(OptionError, match=re.escape("option 'floor' must lie in (0, 1), got 0.0")):
        RMENT({"floor": 0.0})
    with pytest.raises(OptionError, match=re.escape("option 'widen' must be positive, got 0.0")):
        RMENT({"widen": 0.0})
    with pytest.raises(ValueError, match=re.escape("outside the action box")):
        bad = _demos(2, 0, seed=0)
        bad[0] = Trajectory(obs=bad[0].obs, acts=bad[0].acts * 10, infos=None, terminal=False)
        RMENT({"M": 1}).fit(bad, _task(), seed=0)


def _sine_demos(n_clean: int, n_mirrored: int, seed: int) -> list[Trajectory]:
    """An expert whose mean is not linear in the state: ``0.7 (sin 3 s_1, cos 3 s_2)``."""
    rng = np.random.default_rng(seed)
    demos = []
    for d in range(n_clean + n_mirrored):
        obs = rng.uniform(-1, 1, size=(T + 1, 2)).astype(np.float32)
        mean = 0.7 * np.c_[np.sin(3 * obs[:T, 0]), np.cos(3 * obs[:T, 1])]
        acts = np.clip(mean + 0.05 * rng.standard_normal((T, 2)), -1, 1).astype(np.float32)
        if d >= n_clean:
            acts = -acts
        demos.append(Trajectory(obs=obs, acts=acts, infos=None, terminal=False))
    return demos


@pytest.mark.parametrize("m", ["auto", 7, "crossfit"])
def test_box_feature_choice_scores_the_task_map_as_widened_for_the_policy(m) -> None:
    import dataclasses

    from harness.features import LinearFeatures, RBFFeatures

    # The task's map is a 6 x 6 RBF grid with kernels a tenth of the spacing:
    # as given it is near zero between the centres and predicts the sine
    # expert worse than the linear map does; ten times wider it predicts it
    # far better. The held-out choice scores the map the policy will use, so
    # it takes the linear map at widen = 1 and the RBF grid at widen = 10,
    # while trust is decided with the task's own map both times.
    task = dataclasses.replace(_task(), features=RBFFeatures(per_dim=6, width=0.1))
    options = {"M": "auto", "trust": "crossfit"} if m == "crossfit" else {"M": m}
    demos = _sine_demos(7, 3, seed=0)
    narrow = RMENT({**options, "widen": 1.0}).fit(demos, task, seed=0)
    wide = RMENT({**options, "widen": 10.0}).fit(demos, task, seed=0)
    for result in (narrow, wide):
        assert result.diagnostics["trust_features"] == "task"
        assert set(result.diagnostics["feature_scores"]) == {"linear", "task"}
    assert narrow.diagnostics["features"] == "linear"
    assert isinstance(narrow.policy.features, LinearFeatures)
    assert wide.diagnostics["features"] == "task"
    assert wide.policy.features.width == pytest.approx(1.0)
    scores = wide.diagnostics["feature_scores"]
    assert scores["task"] > scores["linear"] + 1.0  # nats per step
    assert narrow.diagnostics["feature_scores"]["linear"] == pytest.approx(scores["linear"])
    np.testing.assert_array_equal(wide.weights, narrow.weights)
    if m != "crossfit":  # the cross-fitted rule with this coarse trust map drops clean ones
        np.testing.assert_allclose(wide.weights, [1 / 7] * 7 + [0.0] * 3, atol=1e-12)


@pytest.mark.parametrize("m", ["auto", 7, "crossfit"])
def test_box_feature_choice_task_and_linear_force_one_map(m) -> None:
    import dataclasses

    from harness.features import RBFFeatures

    # feature_choice="task" uses the task's map for trust and policy with no
    # held-out choice; "linear" uses the linear map for both, which recovers a
    # linear expert's mean.
    task = dataclasses.replace(_task(), features=RBFFeatures(per_dim=2))
    options = {"M": "auto", "trust": "crossfit"} if m == "crossfit" else {"M": m}
    demos = _demos(7, 3, seed=0)
    forced = RMENT({**options, "feature_choice": "task"}).fit(demos, task, seed=0)
    assert (forced.diagnostics["trust_features"], forced.diagnostics["features"]) == (
        "task",
        "task",
    )
    assert forced.diagnostics["feature_scores"] == {}
    np.testing.assert_allclose(forced.weights, [1 / 7] * 7 + [0.0] * 3, atol=1e-12)

    linear = RMENT({**options, "feature_choice": "linear"}).fit(demos, task, seed=0)
    assert (linear.diagnostics["trust_features"], linear.diagnostics["features"]) == (
        "linear",
        "linear",
    )
    np.testing.assert_allclose(linear.weights, [1 / 7] * 7 + [0.0] * 3, atol=1e-12)
    probe = np.random.default_rng(5).uniform(-0.9, 0.9, size=(200, 2)).astype(np.float32)
    greedy, _ = linear.policy.predict(probe, deterministic=True)
    np.testing.assert_allclose(greedy, np.c_[probe, np.ones(200)] @ TRUE_W, atol=0.02)


@pytest.mark.parametrize("m", ["auto", 7])
def test_the_policy_map_is_widened_and_the_trust_map_is_not(m) -> None:
    import dataclasses

    from harness.features import FourierFeatures

    task = dataclasses.replace(_task(), features=FourierFeatures(n_components=60))
    demos = _demos(7, 3, seed=0)
    options = {"M": m, "feature_choice": "task"}
    narrow = RMENT({**options, "widen": 1.0}).fit(demos, task, seed=0)
    wide = RMENT(options).fit(demos, task, seed=0)
    # The same weights: trust is decided with the task's own map either way.
    np.testing.assert_allclose(wide.weights, [1 / 7] * 7 + [0.0] * 3, atol=1e-12)
    np.testing.assert_array_equal(wide.weights, narrow.weights)
    assert narrow.policy.features.bandwidth == 1.0 and wide.policy.features.bandwidth == 2.0
    assert wide.diagnostics["widen"] == 2.0
    # A map given by the caller is used as given.
    given = RMENT({**options, "features": FourierFeatures(n_components=60)}).fit(
        demos, task, seed=0
    )
    assert given.policy.features.bandwidth == 1.0 and given.diagnostics["widen"] == 1.0
