"""Properties every built-in corruption has, checked on the grid world with hypothesis."""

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

EXAMPLES = settings(max_examples=12, deadline=None)


def snapshot(demos):
    """A deep copy of everything in a dataset, arrays included."""
    return copy.deepcopy(demos)


def assert_same(a, b) -> None:
    assert len(a) == len(b)
    for x, y in zip(a.trajectories, b.trajectories, strict=True):
        np.testing.assert_array_equal(x.obs, y.obs)
        np.testing.assert_array_equal(x.acts, y.acts)
        np.testing.assert_array_equal(x.rews, y.rews)
        assert x.acts.dtype == y.acts.dtype and x.terminal == y.terminal
    np.testing.assert_array_equal(a.corrupted, b.corrupted)
    assert (a.env, a.seed, a.sources, a.info) == (b.env, b.seed, b.sources, b.info)


@pytest.mark.parametrize("name", BUILTIN)
@EXAMPLES
@given(count=st.integers(0, 4), seed=st.integers(0, 2**32), replace=st.booleans())
def test_corruption_properties(name, grid, clean, count, seed, replace) -> None:
    corruption = plugins.make_corruption(name)
    before = snapshot(clean)

    out = corruption.apply(clean, grid, count, seed=seed, replace=replace)

    # The input is untouched, the same seed gives the same output.
    assert_same(clean, before)
    assert_same(out, corruption.apply(clean, grid, count, seed=seed, replace=replace))
    # Exactly `count` corrupted, in the positions the record names.
    assert len(out) == len(clean) + (0 if replace else count)
    assert int(out.corrupted.sum()) == count
    record = out.info["corruptions"][-1]
    assert record["indices"] == np.flatnonzero(out.corrupted).tolist()
    assert (record["name"], record["count"], record["replace"], record["seed"]) == (
        name,
        count,
        replace,
        seed,
    )
    assert (out.env, out.seed, out.info["clean_seed"]) == ("gridworld", seed, clean.seed)
    assert len(out.info["episode_seeds"]) == len(out)
    n_actions = grid.spaces[1].n
    for i, trajectory in enumerate(out.trajectories):
        # Actions stay inside the action space.
        assert np.issubdtype(trajectory.acts.dtype, np.integer)
        assert np.all((trajectory.acts >= 0) & (trajectory.acts < n_actions))
        if not out.corrupted[i]:
            # A clean demonstration is the given one, unchanged, in its place.
            assert trajectory is clean.trajectories[i]
            assert out.sources[i] == "expert"
            assert out.info["episode_seeds"][i] == clean.info["episode_seeds"][i]
            continue
        assert out.sources[i] == name
        if replace:
            assert trajectory is not clean.trajectories[i]
    if corruption.relabels:
        # Labels match what changed: every corrupted demonstration has new actions.
        for fraction, i in zip(record["changed_fraction"], record["indices"], strict=True):
            acts = out.trajectories[i].acts
            if replace:
                source = clean.trajectories[i]
                np.testing.assert_array_equal(out.trajectories[i].obs, source.obs)
                assert fraction == pytest.approx(np.mean(acts != source.acts))
            assert 0 < fraction <= 1
    else:
        assert record["changed_fraction"] is None
