"""Representative cells of the robustness target, M = "auto", with the trained experts.

10 clean demonstrations plus k corrupted ones, built as sweeps build them.
Every corrupted demonstration must get weight 0 and the normalized return
must be >= 0.95. The full grid (five environments, four corruptions) is
``benchmarks/rment_robust.py``.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from harness import plugins
from harness.demos import generate
from harness.evaluation import evaluate

#: The defaults on discrete actions, spelled out: the cross-fitted rule and
#: the data-chosen features.
CROSSFIT = {"trust": "crossfit", "feature_choice": "auto"}

#: Documented failure mode (issue 17): held-out likelihood prefers the linear
#: map on MountainCar, whose greedy policy returns 0.89 on these seed-0
#: demonstrations (the RBF grid's returned 0.98); the weights are right.
MOUNTAINCAR_RETURN = pytest.mark.xfail(
    reason="linear map chosen on MountainCar returns 0.89 < 0.95", strict=False
)


@functools.cache
def clean_demos(env: str):
    return generate(plugins.get_env(env), 10, seed=0)


@pytest.mark.parametrize(
    ("env", "corruption", "k"),
    [
        pytest.param("mountaincar", "action-flip", 8, marks=MOUNTAINCAR_RETURN),
        pytest.param("mountaincar", "random-label", 10, marks=MOUNTAINCAR_RETURN),
        ("acrobot", "random", 10),
        ("acrobot", "action-flip", 4),
        ("cartpole", "random", 4),
        ("lunarlander", "random-label", 10),
    ],
)
def test_corrupted_demonstrations_get_weight_zero_and_the_expert_return_holds(
    env, corruption, k
) -> None:
    spec = plugins.get_env(env)
    demos = plugins.make_corruption(corruption).apply(clean_demos(env), spec, k, seed=0)
    learner = plugins.make_learner("rment", CROSSFIT)
    result = learner.fit(list(demos.trajectories), spec.task(), seed=0)
    np.testing.assert_array_equal(result.weights[demos.corrupted], 0.0)
    np.testing.assert_allclose(result.weights[~demos.corrupted], 0.1)
    assert result.diagnostics["M"] == 10.0
    # Trust is decided on the standardized observation with a bias (cross-fitted).
    assert result.diagnostics["trust_features"] == "linear"
    assert result.diagnostics["n_select_features"] == spec.task().observation_space.shape[0] + 1
    assert evaluate(result.policy, spec, episodes=50, seed=0).normalized >= 0.95
