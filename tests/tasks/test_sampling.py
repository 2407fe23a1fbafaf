"""Sampling demonstrations: seeding, replay, greedy actions, and dispatch on the spec's kind."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from harness import plugins
from harness.demos import episode_seeds, generate, policy_seed, replay, rollouts
from harness.envs import gridworld
from harness.envs.references import UniformPolicy


def test_episode_seeds_are_a_prefix_stable_sequence() -> None:
    assert episode_seeds(0, 3) == episode_seeds(0, 5)[:3]
    assert episode_seeds(0, 3) != episode_seeds(1, 3)
    assert policy_seed(0) != policy_seed(1)


def test_first_demonstrations_do_not_depend_on_how_many_are_drawn(mountaincar, mc_demos) -> None:
    more = generate(mountaincar, 5, seed=0)
    for short, long in zip(mc_demos.trajectories, more.trajectories[:3], strict=True):
        np.testing.assert_array_equal(short.obs, long.obs)
        np.testing.assert_array_equal(short.acts, long.acts)


@pytest.mark.parametrize("name", ["mountaincar", "lunarlander"])
def test_every_demonstration_replays_from_its_seed_and_actions(name) -> None:
    spec = plugins.get_env(name)
    demos = generate(spec, 2, seed=4)
    for t, seed in zip(demos.trajectories, demos.aligned_episode_seeds(), strict=True):
        again = replay(spec, t.acts, seed)
        np.testing.assert_array_equal(again.obs, t.obs)
        np.testing.assert_array_equal(again.rews, t.rews)
        assert again.terminal == t.terminal


def test_demo_conventions(mc_demos) -> None:
    assert mc_demos.info["policy"] == "expert" and mc_demos.info["deterministic"] is False
    assert mc_demos.aligned_episode_seeds() == episode_seeds(0, 3)
    for t in mc_demos.trajectories:
        assert t.obs.dtype == np.float32 and t.rews.dtype == np.float64
        assert t.infos is None
        # The expert reaches the flag: a true terminal state, before the horizon.
        assert t.terminal and len(t.acts) < 200 and t.rews.sum() == -len(t.acts)


def test_deterministic_demos_take_the_greedy_action(mountaincar) -> None:
    demos = generate(mountaincar, 2, seed=1, deterministic=True)
    greedy = mountaincar.load_expert(0)
    for t in demos.trajectories:
        np.testing.assert_array_equal(greedy.predict(t.obs[:-1], deterministic=True)[0], t.acts)


def test_sampled_demos_differ_from_greedy_ones(mountaincar, mc_demos) -> None:
    greedy = mountaincar.load_expert(0)
    disagreements = sum(
        int((greedy.predict(t.obs[:-1], deterministic=True)[0] != t.acts).sum())
        for t in mc_demos.trajectories
    )
    assert disagreements > 0


def test_rollouts_of_any_policy_mark_time_limit_cuts_as_not_terminal() -> None:
    spec = plugins.get_env("gridworld")
    space = spec.spaces[1]
    trajectories = rollouts(spec, UniformPolicy(space, seed=0), 30, seed=0)
    cut = [t for t in trajectories if len(t.acts) == spec.horizon and t.obs[-1] != gridworld.GOAL]
    assert cut and not any(t.terminal for t in cut)
    assert all(t.terminal for t in trajectories if t.obs[-1] == gridworld.GOAL)


def test_generate_dispatches_to_specs_of_another_kind() -> None:
    calls = []

    @dataclasses.dataclass(frozen=True)
    class TeamSpec(type(plugins.get_env("gridworld"))):
        def generate(self, n, *, seed, deterministic=False):
            calls.append((n, seed, deterministic))
            return "team demos"

    team = TeamSpec(
        name="team", gym_id="x", horizon=1, description="", expert="", kind="pettingzoo"
    )
    assert generate(team, 4, seed=2, deterministic=True) == "team demos"
    assert calls == [(4, 2, True)]


def test_generate_needs_at_least_one(mountaincar) -> None:
    with pytest.raises(ValueError, match="Need at least one demonstration, got n=0."):
        generate(mountaincar, 0, seed=0)
