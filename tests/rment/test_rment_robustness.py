"""The first implementation's automatic rule (``trust = "in-sample"``, the task's map) on its cells.

RM-ENT's defaults (the cross-fitted rule, data-chosen features) are checked
in ``test_rment_crossfit_robustness.py``; this keeps the in-sample rule, still
an option and the rule of ``Box`` actions, honest on the cells it was
measured on: 10 clean demonstrations plus k corrupted ones, built as sweeps build them.
Every corrupted demonstration must get weight 0 and the normalized return
must be >= 0.95. The full grid (both environments, three corruptions,
k in {2, 4, 6, 8, 10}) is ``benchmarks/rment_robustness.py``.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from harness import plugins
from harness.demos import generate
from harness.evaluation import evaluate


@functools.cache
def clean_demos(env: str):
    return generate(plugins.get_env(env), 10, seed=0)


@pytest.mark.parametrize(
    ("env", "corruption", "k"),
    [
        ("mountaincar", "action-flip", 8),
        ("mountaincar", "random-label", 10),
        ("acrobot", "random", 10),
        ("acrobot", "action-flip", 4),
    ],
)
def test_corrupted_demonstrations_get_weight_zero_and_the_expert_return_holds(
    env, corruption, k
) -> None:
    spec = plugins.get_env(env)
    demos = plugins.make_corruption(corruption).apply(clean_demos(env), spec, k, seed=0)
    options = {"trust": "in-sample", "feature_choice": "task"}
    result = plugins.make_learner("rment", options).fit(
        list(demos.trajectories), spec.task(), seed=0
    )
    np.testing.assert_array_equal(result.weights[demos.corrupted], 0.0)
    np.testing.assert_allclose(result.weights[~demos.corrupted], 0.1)
    assert result.diagnostics["M"] == 10.0
    if env == "mountaincar":  # weights chosen on the 7 x 7 grid, the policy on 15 x 15
        assert (result.diagnostics["n_select_features"], result.diagnostics["n_features"]) == (
            50,
            226,
        )
    assert evaluate(result.policy, spec, episodes=50, seed=0).normalized >= 0.95
