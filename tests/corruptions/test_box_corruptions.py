"""The built-in corruptions on a Box action space (Pendulum-v1), with exact ground truth.

The expert is scripted here (a saturating PD controller on the pendulum's
angle, plus seeded Gaussian noise when sampled) so the tests need no trained
expert; its actions pile up at the bounds, where clipping matters.
"""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest

from harness import Demonstrations, plugins
from harness.corruptions.action_flip import ActionFlip
from harness.corruptions.adversary import StructuredAdversary
from harness.corruptions.kinds import box_bounds
from harness.corruptions.step_noise import StepNoise
from harness.demos import generate, replay
from harness.envs.spec import EnvSpec
from harness.policy import BoxPolicy
from harness.seeding import derive_seed

#: The PD gains: torque = -KP sin(theta) - KD theta_dot, clipped to [-2, 2].
KP, KD = 10.0, 2.0
#: Standard deviation of the sampled expert's torque noise.
EXPERT_NOISE = 0.1


class PDExpert(BoxPolicy):
    """A linear controller of the pendulum: greedy is the clipped PD torque."""

    def __init__(self, seed: int) -> None:
        super().__init__(np.array([-2.0], np.float32), np.array([2.0], np.float32), seed=seed)

    def mean_action(self, observations: np.ndarray) -> np.ndarray:
        obs = np.asarray(observations, np.float64)
        return (-KP * obs[:, 1] - KD * obs[:, 2])[:, None]

    def draw_action(self, observations: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        mean = self.mean_action(observations)
        return mean + EXPERT_NOISE * rng.standard_normal(mean.shape)


def pd_expert(spec: EnvSpec, seed: int) -> PDExpert:
    """The expert factory of :data:`PENDULUM` (``(spec, seed) -> Policy``)."""
    return PDExpert(seed)


PENDULUM = EnvSpec(
    "pendulum-pd", "Pendulum-v1", 60, "", "tests.corruptions.test_box_corruptions:pd_expert"
)
LOW, HIGH = -2.0, 2.0


@pytest.fixture(scope="module")
def clean() -> Demonstrations:
    return generate(PENDULUM, 3, seed=0)


def _fresh_expert(seed: int, count: int) -> Demonstrations:
    """The expert demonstrations a relabeling corruption of ``seed`` relabels in add mode."""
    return PENDULUM.generate(count, seed=derive_seed(seed, "expert-states"))


def _in_bounds(out: Demonstrations) -> None:
    for trajectory in out.trajectories:
        assert trajectory.acts.shape == (len(trajectory.obs) - 1, 1)
        assert trajectory.acts.dtype == np.float32
        assert np.all((trajectory.acts >= LOW) & (trajectory.acts <= HIGH))


@pytest.mark.parametrize("name", ["action-flip", "random-label", "step-noise"])
@pytest.mark.parametrize("replace", [False, True])
def test_relabeling_keeps_states_marks_exactly_the_changed_and_stays_in_bounds(
    name, replace, clean
) -> None:
    out = plugins.make_corruption(name).apply(clean, PENDULUM, 2, seed=4, replace=replace)
    _in_bounds(out)
    record = out.corruptions[-1]
    assert out.corrupted.tolist() == [i in record.indices for i in range(len(out))]
    originals = (
        [clean.trajectories[i] for i in record.indices]
        if replace
        else list(_fresh_expert(4, 2).trajectories)
    )
    for i, original, fraction in zip(
        record.indices, originals, record.changed_fraction, strict=True
    ):
        made = out.trajectories[i]
        np.testing.assert_array_equal(made.obs, original.obs)
        changed = (made.acts != original.acts).any(axis=1)
        assert changed.any() and fraction == pytest.approx(changed.mean())
    for i in np.flatnonzero(~out.corrupted):
        assert out.trajectories[i] in clean.trajectories


def test_action_flip_mirrors_within_the_bounds_and_twice_is_the_identity(clean) -> None:
    out = ActionFlip().apply(clean, PENDULUM, 2, seed=4)
    for made, original in zip(out.trajectories[3:], _fresh_expert(4, 2).trajectories, strict=True):
        np.testing.assert_array_equal(made.acts, LOW + HIGH - original.acts)
    low, high = np.array([-1.0, 0.0]), np.array([3.0, 0.5])
    actions = np.array([[-1.0, 0.0], [3.0, 0.5], [0.25, 0.125]])
    flip = ActionFlip()
    once = flip.relabel_box(actions, low, high, np.random.default_rng(0))
    np.testing.assert_array_equal(once, [[3.0, 0.5], [-1.0, 0.0], [1.75, 0.375]])
    np.testing.assert_array_equal(flip.relabel_box(once, low, high, None), actions)


def test_random_label_is_uniform_over_the_box() -> None:
    actions = np.zeros((20000, 1), np.float32)
    labels = plugins.make_corruption("random-label").relabel_box(
        actions, np.array([LOW], np.float32), np.array([HIGH], np.float32), np.random.default_rng(1)
    )
    assert labels.dtype == np.float32 and labels.min() >= LOW and labels.max() <= HIGH
    # Uniform on [-2, 2]: mean 0, variance 16/12; standard errors 0.008 and 0.008.
    assert abs(labels.mean()) < 0.04
    assert labels.var() == pytest.approx(16 / 12, abs=0.04)


def test_step_noise_scale_is_relative_to_the_range_and_clipped() -> None:
    actions = np.zeros((20000, 1), np.float32)
    low, high = np.array([LOW], np.float32), np.array([HIGH], np.float32)
    noisy = StepNoise({"p": 1.0, "scale": 0.05}).relabel_box(
        actions, low, high, np.random.default_rng(2)
    )
    # Noise of standard deviation 0.05 * 4 = 0.2, never clipped from 0.
    assert noisy.std() == pytest.approx(0.2, rel=0.03)
    partial = StepNoise({"p": 0.3, "scale": 0.05}).relabel_box(
        actions, low, high, np.random.default_rng(2)
    )
    assert (partial != 0).mean() == pytest.approx(0.3, abs=0.02)
    at_bound = np.full((2000, 1), HIGH, np.float32)
    pushed = StepNoise({"p": 1.0, "scale": 1.0}).relabel_box(
        at_bound, low, high, np.random.default_rng(3)
    )
    assert pushed.max() == HIGH and pushed.min() >= LOW
    # About half the draws push outward and are clipped back to the bound.
    assert (pushed == HIGH).mean() == pytest.approx(0.5, abs=0.05)
    with pytest.raises(Exception, match=re.escape("option 'scale' must be positive, got 0")):
        StepNoise({"scale": 0})


@pytest.mark.parametrize("name", ["random", "structured-adversary"])
def test_rollouts_are_real_episodes_in_bounds_and_reproducible(name, clean) -> None:
    corruption = plugins.make_corruption(name)
    out = corruption.apply(clean, PENDULUM, 2, seed=7)
    _in_bounds(out)
    again = corruption.apply(clean, PENDULUM, 2, seed=7)
    for i in (3, 4):
        trajectory = out.trajectories[i]
        np.testing.assert_array_equal(trajectory.acts, again.trajectories[i].acts)
        replayed = replay(PENDULUM, trajectory.acts, out.aligned_episode_seeds()[i])
        np.testing.assert_array_equal(replayed.obs, trajectory.obs)


def test_random_rollouts_spread_over_the_box(clean) -> None:
    out = plugins.make_corruption("random").apply(clean, PENDULUM, 4, seed=7)
    acts = np.concatenate([t.acts for t in out.trajectories[3:]])
    assert acts.min() < -1.8 and acts.max() > 1.8 and abs(acts.mean()) < 0.3


def test_structured_adversary_plays_the_mirrored_expert(clean) -> None:
    out = StructuredAdversary({"deterministic": True}).apply(clean, PENDULUM, 2, seed=7)
    for trajectory in out.trajectories[3:]:
        torque = np.clip(-KP * trajectory.obs[:-1, 1] - KD * trajectory.obs[:-1, 2], LOW, HIGH)
        np.testing.assert_allclose(trajectory.acts[:, 0], -torque, rtol=1e-6, atol=1e-6)


def test_permutations_and_unbounded_boxes_are_refused(clean) -> None:
    with pytest.raises(ValueError, match=re.escape("option 'permutation' is for discrete actions")):
        ActionFlip({"permutation": [1, 0]}).apply(clean, PENDULUM, 1, seed=0)
    with pytest.raises(ValueError, match=re.escape("option 'permutation' is for discrete actions")):
        StructuredAdversary({"permutation": [1, 0]}).apply(clean, PENDULUM, 1, seed=0)
    unbounded = EnvSpec("free", "Pendulum-v1", 10, "", "unused:factory")
    unbounded.__dict__["spaces"] = (
        PENDULUM.spaces[0],
        gym.spaces.Box(-np.inf, np.inf, (1,), np.float32),
    )
    with pytest.raises(
        ValueError,
        match=re.escape(
            "The corruption 'action-flip' needs a bounded Box action space; environment 'free'"
        ),
    ):
        box_bounds(unbounded, "corruption 'action-flip'")
