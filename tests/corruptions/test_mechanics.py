"""The shared add/replace mechanics of Corruption.apply, and its errors."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from harness import Demonstrations, plugins
from harness.corruption import Corrupted, Corruption
from harness.corruptions.action_flip import ActionFlip
from harness.corruptions.kinds import RelabelCorruption
from harness.corruptions.random_rollouts import RandomRollouts
from harness.demos import episode_seeds, generate, rollouts
from harness.envs.spec import EnvSpec
from harness.seeding import derive_seed


def test_add_keeps_the_given_demonstrations_first(grid, clean) -> None:
    out = RandomRollouts().apply(clean, grid, 2, seed=1)
    assert out.trajectories[:4] == clean.trajectories
    assert out.corrupted.tolist() == [False] * 4 + [True] * 2
    assert out.sources == ("expert",) * 4 + ("random",) * 2
    assert out.aligned_episode_seeds()[:4] == clean.aligned_episode_seeds()


def test_replace_picks_among_the_clean_demonstrations_only(grid, clean) -> None:
    once = ActionFlip().apply(clean, grid, 3, seed=0, replace=True)
    twice = RandomRollouts().apply(once, grid, 1, seed=0, replace=True)
    assert twice.corrupted.all()
    assert [r.name for r in twice.corruptions] == ["action-flip", "random"]
    assert twice.clean_seed == clean.seed
    (new,) = twice.corruptions[1].indices
    assert not once.corrupted[new] and twice.sources[new] == "random"
    with pytest.raises(
        ValueError,
        match=re.escape(
            "Cannot corrupt 1 of the given demonstrations in replace mode: the dataset has "
            "only 0 clean ones (of 4)."
        ),
    ):
        ActionFlip().apply(twice, grid, 1, seed=0, replace=True)


def test_different_seeds_corrupt_different_demonstrations(grid, clean) -> None:
    picks = {
        tuple(ActionFlip().apply(clean, grid, 2, seed=s, replace=True).corruptions[0].indices)
        for s in range(10)
    }
    assert len(picks) > 1


def test_relabeling_corruptions_of_one_seed_share_their_expert_states(grid, clean) -> None:
    flipped = ActionFlip().apply(clean, grid, 2, seed=9)
    labeled = plugins.make_corruption("random-label").apply(clean, grid, 2, seed=9)
    for a, b in zip(flipped.trajectories[4:], labeled.trajectories[4:], strict=True):
        np.testing.assert_array_equal(a.obs, b.obs)
    assert flipped.aligned_episode_seeds() == labeled.aligned_episode_seeds()


def test_count_zero_copies_the_dataset_with_a_record(grid, clean) -> None:
    out = ActionFlip().apply(clean, grid, 0, seed=0)
    assert out.trajectories == clean.trajectories and not out.corrupted.any()
    assert out.corruptions[0].indices == ()


def test_refuses_demonstrations_of_another_environment(grid, clean) -> None:
    other = EnvSpec("cartpole", "CartPole-v1", 500, "", "harness.envs.experts:load_expert")
    with pytest.raises(
        ValueError,
        match=re.escape(
            "The demonstrations are of environment 'gridworld', "
            "but the corruption was given environment 'cartpole'."
        ),
    ):
        ActionFlip().apply(clean, other, 1, seed=0)


@pytest.mark.parametrize(
    ("count", "seed", "message"),
    [
        (-1, 0, "count must be a non-negative integer, got -1."),
        (1.5, 0, "count must be a non-negative integer, got 1.5."),
        (1, -3, "seed must be a non-negative integer, got -3."),
    ],
)
def test_rejects_bad_counts_and_seeds(grid, clean, count, seed, message) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        ActionFlip().apply(clean, grid, count, seed=seed)


def test_refuses_fresh_expert_episodes_that_repeat_given_ones(grid) -> None:
    # A dataset sampled with exactly the seed the corruption's fresh expert uses.
    overlapping = generate(grid, 2, seed=derive_seed(5, "expert-states"))
    shared = sorted(episode_seeds(derive_seed(5, "expert-states"), 2))
    with pytest.raises(ValueError, match=re.escape(f"share episode seeds {shared}")):
        ActionFlip().apply(overlapping, grid, 2, seed=5)


def test_needs_a_discrete_action_space() -> None:
    pendulum = EnvSpec("pendulum", "Pendulum-v1", 20, "", "unused:factory")

    class Zero:
        def predict(self, observation, state=None, episode_start=None, deterministic=False):
            return np.zeros((1, 1), dtype=np.float32), state

    data = Demonstrations.clean(rollouts(pendulum, Zero(), 1, seed=0), "pendulum", seed=0)
    with pytest.raises(
        ValueError,
        match=re.escape(
            "The corruption 'shift' needs a Discrete action space with actions 0..n-1; "
            "environment 'pendulum' has Box(-2.0, 2.0, (1,), float32)."
        ),
    ):
        # The built-in corruptions define their Box form; one without it is refused.
        Shift(1).apply(data, pendulum, 1, seed=0, replace=True)


class Shift(RelabelCorruption):
    """Adds a constant to every action (a plugin author's mistake, made on purpose)."""

    name = "shift"

    def __init__(self, by: int) -> None:
        super().__init__()
        self.by = by

    def relabel(self, actions, n_actions, rng):
        return actions + self.by


class Truncate(Corruption):
    """Relabels by dropping the last step, or makes one demonstration too many."""

    name = "truncate"

    def __init__(self, extra: bool) -> None:
        super().__init__()
        self.extra = extra

    def _corrupt(self, spec, originals, count, *, seed):
        short = [
            dataclasses.replace(t, obs=t.obs[:-1], acts=t.acts[:-1], rews=t.rews[:-1])
            for t in originals
        ]
        return Corrupted(tuple(short + short[:1] if self.extra else short))


def test_checks_what_a_relabeling_corruption_returns(grid, clean) -> None:
    with pytest.raises(
        ValueError,
        match=re.escape("'shift' gave demonstration 0 of the 2 it relabels actions outside 0..3"),
    ):
        Shift(4).apply(clean, grid, 2, seed=0)
    with pytest.raises(
        ValueError, match=re.escape("'shift' left trajectory 4 unchanged (every action kept)")
    ):
        Shift(0).apply(clean, grid, 1, seed=0)
    with pytest.raises(
        ValueError, match=re.escape("'truncate' gave trajectory 4 actions of shape")
    ):
        Truncate(extra=False).apply(clean, grid, 1, seed=0)
    with pytest.raises(
        RuntimeError, match=re.escape("'truncate' made 2 demonstrations, but was asked for 1.")
    ):
        Truncate(extra=True).apply(clean, grid, 1, seed=0)


@dataclasses.dataclass(frozen=True)
class Team(EnvSpec):
    """A multi-agent spec in miniature: it corrupts joint demonstrations itself."""

    def corrupt(self, corruption, demos, count, *, seed, replace=False):
        return ("joint", corruption.name, len(demos), count, seed, replace)


def test_a_multiagent_spec_applies_the_corruption_itself(grid, clean) -> None:
    team = Team("gridworld", grid.gym_id, 25, "", grid.expert, kind="pettingzoo")
    assert ActionFlip().apply(clean, team, 2, seed=1, replace=True) == (
        "joint",
        "action-flip",
        4,
        2,
        1,
        True,
    )
