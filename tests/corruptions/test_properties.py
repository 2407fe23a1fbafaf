"""Properties of every built-in corruption: on the grid world (hypothesis) and MountainCar."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from harness import plugins

#: The corruptions of ``harness.corruptions`` (the multi-agent ``traitor`` lives elsewhere).
BUILTIN = [
    n
    for n in plugins.corruptions.names()
    if plugins.corruptions.info(n).value.startswith("harness.corruptions.")
]


def assert_same(a, b) -> None:
    assert len(a) == len(b)
    for x, y in zip(a.trajectories, b.trajectories, strict=True):
        np.testing.assert_array_equal(x.obs, y.obs)
        np.testing.assert_array_equal(x.acts, y.acts)
        np.testing.assert_array_equal(x.rews, y.rews)
        assert x.acts.dtype == y.acts.dtype and x.terminal == y.terminal
    np.testing.assert_array_equal(a.corrupted, b.corrupted)
    assert (a.env, a.seed, a.sources, a.info) == (b.env, b.seed, b.sources, b.info)


def check_properties(name, spec, clean, count, seed, replace) -> None:
    corruption = plugins.make_corruption(name)
    before = copy.deepcopy(clean)

    out = corruption.apply(clean, spec, count, seed=seed, replace=replace)

    # The input is untouched, the same seed gives the same output.
    assert_same(clean, before)
    assert_same(out, corruption.apply(clean, spec, count, seed=seed, replace=replace))
    # Exactly `count` corrupted, in the positions the record names.
    assert len(out) == len(clean) + (0 if replace else count)
    assert int(out.corrupted.sum()) == count
    record = out.corruptions[-1]
    assert list(record.indices) == np.flatnonzero(out.corrupted).tolist()
    assert (record.name, record.count, record.replace, record.seed) == (
        name,
        count,
        replace,
        seed,
    )
    assert (out.env, out.seed, out.clean_seed) == (spec.name, seed, clean.seed)
    assert len(out.aligned_episode_seeds()) == len(out)
    n_actions = spec.spaces[1].n
    for i, trajectory in enumerate(out.trajectories):
        # Actions stay inside the action space, with the dataset's dtype.
        assert trajectory.acts.dtype == clean.trajectories[0].acts.dtype
        assert np.all((trajectory.acts >= 0) & (trajectory.acts < n_actions))
        if not out.corrupted[i]:
            # A clean demonstration is the given one, unchanged, in its place.
            assert trajectory is clean.trajectories[i]
            assert out.sources[i] == "expert"
            assert out.aligned_episode_seeds()[i] == clean.aligned_episode_seeds()[i]
            continue
        assert out.sources[i] == name
        if replace:
            assert trajectory is not clean.trajectories[i]
    if not corruption.relabels:
        assert record.changed_fraction is None
        return
    # Labels match what changed: every corrupted demonstration has new actions on
    # the states of an expert demonstration.
    for fraction, i in zip(record.changed_fraction, record.indices, strict=True):
        assert 0 < fraction <= 1
        if replace:
            source = clean.trajectories[i]
            np.testing.assert_array_equal(out.trajectories[i].obs, source.obs)
            assert fraction == pytest.approx(np.mean(out.trajectories[i].acts != source.acts))


@pytest.mark.parametrize("name", BUILTIN)
@settings(max_examples=12, deadline=None)
@given(count=st.integers(0, 4), seed=st.integers(0, 2**32), replace=st.booleans())
def test_properties_on_the_grid_world(name, grid, clean, count, seed, replace) -> None:
    check_properties(name, grid, clean, count, seed, replace)


@pytest.mark.parametrize("name", BUILTIN)
@pytest.mark.parametrize("replace", [False, True])
def test_properties_on_mountaincar(name, replace, mountaincar) -> None:
    spec, clean = mountaincar
    check_properties(name, spec, clean, 2, 7, replace)
