"""RM-ENT as a registered learner: options, fit results, the policy, errors."""

from __future__ import annotations

import dataclasses
import functools
import re

import gymnasium as gym
import numpy as np
import pytest

from harness import plugins
from harness.options import OptionError
from rment_plugin.learner import RMENT
from rment_plugin.options import RMENTOptions
from rment_plugin.policy import LogLinearPolicy


@pytest.fixture(scope="module")
def grid_task():
    return plugins.get_env("gridworld").task()


@pytest.fixture()
def grid_demos(grid_paths, grid_random_walks):
    return [grid_paths["correct_1"], grid_paths["correct_2"], *grid_random_walks(0)]


def test_registered_through_its_own_distribution() -> None:
    assert plugins.learners.info("rment").distribution == "rment-plugin"
    assert plugins.learners.load("rment") is RMENT
    assert RMENT.description().startswith("RM-ENT: robust max-ent behavior cloning")


@pytest.mark.parametrize(
    ("text", "value"), [("3", 3), ("0.5", 0.5), ("auto", "auto"), ("1.0", 1.0)]
)
def test_m_option_parses_counts_fractions_and_auto(text, value) -> None:
    m = plugins.make_learner("rment", {"M": text}).options.M
    assert m == value and type(m) is type(value)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (
            "most",
            "RM-ENT option 'M' must be a count (an integer >= 1), a fraction in (0, 1] or "
            "'auto'; got 'most'.",
        ),
        (
            "0",
            "RM-ENT option 'M' must be a count (an integer >= 1), a fraction in (0, 1] or "
            "'auto'; got 0.",
        ),
        ("2.5", "got 2.5. A count must be given as an integer."),
        ("-0.5", "got -0.5. A count must be given as an integer."),
    ],
)
def test_bad_m_is_rejected_with_what_is_allowed(value, message) -> None:
    with pytest.raises(OptionError, match=re.escape(message)):
        plugins.make_learner("rment", {"M": value})


def test_other_bad_options_are_rejected() -> None:
    with pytest.raises(
        OptionError, match=re.escape("RM-ENT option 'l2' must be positive, got 0.0.")
    ):
        RMENTOptions(l2=0.0)
    with pytest.raises(OptionError, match=re.escape("Did you mean 'restarts'?")):
        plugins.make_learner("rment", {"restart": "3"})


def test_count_above_the_number_of_demonstrations_fails_at_fit(grid_task, grid_demos) -> None:
    with pytest.raises(
        ValueError, match=re.escape("RM-ENT option M=6 exceeds the 5 demonstrations")
    ):
        RMENT({"M": "6"}).fit(grid_demos, grid_task, seed=0)


def test_weights_are_w_over_m_and_diagnostics_explain_them(grid_task, grid_demos) -> None:
    result = RMENT({"M": "2"}).fit(grid_demos, grid_task, seed=0)
    np.testing.assert_allclose(result.weights, [0.5, 0.5, 0, 0, 0], atol=1e-12)
    d = result.diagnostics
    assert d["M"] == 2.0 and d["M_option"] == 2
    assert d["method"] == "enumeration" and d["inner_fits"] == 10
    scores = np.array(d["scores"])
    assert scores.shape == (5,) and scores[:2].min() > scores[2:].max()
    assert d["uniform_score"] == pytest.approx(-np.log(4))
    assert d["n_transitions"] == sum(len(t.acts) for t in grid_demos)
    # The default feature choice: the 25 one-hot cells and a constant.
    assert d["features"] == "task+bias" and d["n_features"] == 26
    assert d["unconverged"] == 0 and d["iterations"] > 0
    assert result.env_steps == 0 and result.fit_seconds > 0


def test_the_default_trust_rule_on_discrete_actions_is_the_cross_fitted_one(
    grid_task, grid_demos
) -> None:
    assert RMENT().fit(grid_demos, grid_task, seed=0).diagnostics["trust"] == "crossfit"


def test_a_fraction_of_the_demonstrations_may_split_a_weight(grid_task, grid_demos) -> None:
    result = RMENT({"M": "0.5"}).fit(grid_demos, grid_task, seed=0)
    assert result.diagnostics["M"] == pytest.approx(2.5)
    np.testing.assert_allclose(np.sort(result.weights), [0, 0, 0.2, 0.4, 0.4], atol=1e-12)


def test_same_seed_same_fit_and_samples(grid_task, grid_demos) -> None:
    first = RMENT({"M": "3", "exact_limit": "0"}).fit(grid_demos, grid_task, seed=4)
    second = RMENT({"M": "3", "exact_limit": "0"}).fit(grid_demos, grid_task, seed=4)
    np.testing.assert_array_equal(first.weights, second.weights)
    cells = np.arange(25).repeat(20)
    np.testing.assert_array_equal(first.policy.predict(cells)[0], second.policy.predict(cells)[0])


def test_policy_is_greedy_when_deterministic_and_samples_otherwise(grid_paths) -> None:
    from harness.features import OneHotFeatures

    params = np.zeros((25, 4))
    params[20] = [0.0, np.log(3.0), 0.0, 0.0]  # pi(.|20) = (1, 3, 1, 1) / 6
    policy = LogLinearPolicy(OneHotFeatures(25), params, seed=0)
    cells = np.full(60_000, 20)
    greedy, state = policy.predict(cells, state=None, deterministic=True)
    assert state is None and set(greedy.tolist()) == {1}
    counts = np.bincount(policy.predict(cells)[0], minlength=4) / len(cells)
    np.testing.assert_allclose(counts, [1 / 6, 1 / 2, 1 / 6, 1 / 6], atol=0.01)
    # Tied logits (a cell no demonstration constrains) go to the lowest action.
    assert policy.predict(np.array([7]), deterministic=True)[0].tolist() == [0]
    np.testing.assert_allclose(policy.action_probabilities(np.array([7])), [[0.25] * 4])


def test_other_action_spaces_and_missing_features_are_refused(grid_task, grid_demos) -> None:
    other = dataclasses.replace(grid_task, action_space=gym.spaces.MultiDiscrete([4]))
    with pytest.raises(
        ValueError,
        match=re.escape(
            "RM-ENT needs a discrete or a bounded Box action space; task 'gridworld' has "
            "MultiDiscrete("
        ),
    ):
        RMENT().fit(grid_demos, other, seed=0)
    bare = dataclasses.replace(grid_task, features=None)
    with pytest.raises(ValueError, match=re.escape("Task 'gridworld' has no default feature map")):
        RMENT().fit(grid_demos, bare, seed=0)


def test_a_feature_map_can_be_given_in_code(grid_task, grid_demos) -> None:
    from harness.features import RBFFeatures

    result = RMENT(RMENTOptions(M=2, features=RBFFeatures(per_dim=5))).fit(
        grid_demos, grid_task, seed=0
    )
    assert result.diagnostics["n_features"] == 6  # 5 centres on the cell index, plus the bias


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"trust": "vote"}, "option 'trust' must be one of auto, crossfit, in-sample; got 'vote'."),
        ({"length": "max"}, "RM-ENT option 'length' must be one of average, total; got 'max'."),
        ({"folds": "1"}, "RM-ENT option 'folds' must be >= 2, got 1."),
    ],
)
def test_bad_crossfit_options_are_rejected(options, message) -> None:
    with pytest.raises(OptionError, match=re.escape(message)):
        plugins.make_learner("rment", options)


def test_a_linear_map_of_a_cell_index_is_refused(grid_task, grid_demos) -> None:
    with pytest.raises(
        ValueError,
        match=re.escape(
            "RM-ENT option feature_choice='linear' needs vector observations; task 'gridworld' "
            "has Discrete(25). Use feature_choice='task'."
        ),
    ):
        RMENT({"feature_choice": "linear"}).fit(grid_demos, grid_task, seed=0)


def test_feature_choice_picks_the_map_that_predicts_held_out_demonstrations(make_instance):
    from harness.features import LinearFeatures, OneHotFeatures
    from rment_plugin.choice import choose_features

    # Vector states whose actions are a linear function of the state: the
    # linear map generalizes; 4 one-hot bins of the first coordinate cannot.
    rng = np.random.default_rng(0)
    from imitation.data.types import Trajectory

    demos = []
    for _ in range(6):
        obs = rng.normal(size=(41, 2))
        acts = (obs[:-1, 1] > 0.3 * obs[:-1, 0]).astype(np.int64)
        demos.append(Trajectory(obs=obs, acts=acts, infos=None, terminal=True))

    class Bins(OneHotFeatures):
        def transform(self, observations):
            cells = np.clip(((observations[:, 0] + 2) * 1).astype(int), 0, 3)
            return super().transform(cells)

    from rment_plugin.data import stack_demos

    maps = {"linear": LinearFeatures(), "task": Bins(4)}
    stack = functools.partial(stack_demos, demos, n_actions=2)
    name, fitted, scores = choose_features(
        demos, np.ones(6, dtype=bool), maps, stack, 1e-3, "total", seed=0
    )
    assert name == "linear" and scores["linear"] > scores["task"]
    assert fitted.n_features == 3
