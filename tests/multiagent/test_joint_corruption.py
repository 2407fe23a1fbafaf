from __future__ import annotations

import numpy as np
import pytest

from harness import plugins
from harness.multiagent.sharing import TeamLayout, joint_episodes

BUILTIN = ["action-flip", "random", "structured-adversary", "random-label", "step-noise"]


@pytest.mark.parametrize("name", BUILTIN)
@pytest.mark.parametrize("replace", [False, True])
def test_corruptions_apply_to_whole_joint_demonstrations(spread, clean, name, replace) -> None:
    corruption = plugins.make_corruption(name)
    result = spread.corrupt(corruption, clean, 2, seed=3, replace=replace)
    layout = TeamLayout.of(result)
    groups = layout.groups()
    assert len(groups) == (4 if replace else 6)
    record = result.corruptions[-1]
    assert record.name == name and record.replace is replace and len(record.episodes) == 2
    for e, group in enumerate(groups):
        labels = result.corrupted[group]
        if e in record.episodes:
            assert labels.any()
            if not corruption.relabels:
                assert labels.all()
        else:
            assert not labels.any()
            # A joint episode the corruption did not choose is the given one, untouched.
            originals = [clean.trajectories[i] for i in TeamLayout.of(clean).groups()[e]]
            assert [result.trajectories[i] for i in group] == originals
    assert list(record.indices) == np.flatnonzero(result.corrupted).tolist()
    assert [result.sources[i] for i in record.indices] == [name] * len(record.indices)
    assert len(result.aligned_episode_seeds()) == len(result)
    joint_episodes(result)  # identities and lengths stay consistent


@pytest.mark.parametrize("replace", [False, True])
def test_relabeled_agents_are_labeled_exactly_when_their_own_actions_changed(
    spread, clean, replace
) -> None:
    # At p = 0.02 the noise often misses an agent; that agent stays a clean expert trajectory.
    corruption = plugins.make_corruption("step-noise", {"p": 0.02})
    result = spread.corrupt(corruption, clean, 4, seed=1, replace=replace)
    fresh = spread.generate(4, seed=0) if replace else None
    changed = []
    for i in result.corruptions[-1].episodes:
        for k in range(3):
            made = result.trajectories[3 * i + k]
            if replace:
                original = fresh.trajectories[3 * i + k]
                np.testing.assert_array_equal(made.obs, original.obs)
                changed.append(not np.array_equal(made.acts, original.acts))
            assert result.corrupted[3 * i + k] == (result.sources[3 * i + k] == "step-noise")
    if replace:
        assert result.corrupted[:12].tolist() == [
            c for i in range(4) for c in (changed[3 * i : 3 * i + 3])
        ]
    assert 0 < result.corrupted.sum() < 12


def test_joint_corruption_is_deterministic(spread, clean) -> None:
    corruption = plugins.make_corruption("random")
    first = spread.corrupt(corruption, clean, 2, seed=9)
    second = spread.corrupt(corruption, clean, 2, seed=9)
    for a, b in zip(first.trajectories, second.trajectories, strict=True):
        np.testing.assert_array_equal(a.obs, b.obs)
        np.testing.assert_array_equal(a.acts, b.acts)
    assert first.info == second.info


def test_random_joint_demonstrations_are_real_episodes(spread, clean) -> None:
    # A rolled-out joint demonstration replays in the parallel environment from its seed.
    result = spread.corrupt(plugins.make_corruption("random"), clean, 1, seed=2)
    episode = joint_episodes(result)[-1]
    env = spread.make_parallel_env()
    observations, _ = env.reset(seed=result.aligned_episode_seeds()[-1])
    for t in range(len(episode)):
        for k, agent in enumerate(spread.agents):
            np.testing.assert_array_equal(observations[agent], episode.observations[k, t])
        observations, *_ = env.step(
            {a: int(episode.actions[k, t]) for k, a in enumerate(spread.agents)}
        )
    env.close()


def test_corruption_apply_dispatches_to_the_joint_application(spread, clean) -> None:
    corruption = plugins.make_corruption("action-flip")
    via_apply = corruption.apply(clean, spread, 2, seed=5)
    via_spec = spread.corrupt(corruption, clean, 2, seed=5)
    assert via_apply.info == via_spec.info
    np.testing.assert_array_equal(via_apply.corrupted, via_spec.corrupted)
