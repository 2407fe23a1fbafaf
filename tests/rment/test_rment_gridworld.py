"""The paper's grid-world experiment (Appendix C, Table 1), with M = 2 as in the paper.

The paper's table pairs the adversarial demonstration with two copies of
correct path 1 and the random ones with two copies of correct path 2; the
variants with two different correct paths are checked as well. Accuracy is
the share of the 24 non-goal cells whose greedy action is optimal (the
paper's 83 % and 92 % are 20/24 and 22/24). Cells no demonstration visits
have tied logits, and the greedy policy then takes action 0 (up), which is
optimal everywhere except in the top row.
"""

from __future__ import annotations

import numpy as np
import pytest

from harness import plugins
from harness.envs import gridworld

accuracy = gridworld.greedy_accuracy


def fit(demos, m="2", features="task"):
    # The paper's features are one-hot cells (feature_choice="task").
    task = plugins.get_env("gridworld").task()
    options = {"M": m, "feature_choice": features}
    return plugins.make_learner("rment", options).fit(demos, task, seed=0)


@pytest.mark.parametrize(
    ("case", "names", "weights", "expected_accuracy", "paper_accuracy"),
    [
        ("mixture of correct", ["correct_1", "correct_2"], [0.5, 0.5], 24 / 24, 1.00),
        (
            "correct & adversarial",
            ["correct_1", "correct_1", "adversarial"],
            [0.5, 0.5, 0.0],
            20 / 24,
            0.83,
        ),
        (
            "correct & random",
            ["correct_2", "correct_2", "random"],
            [0.5, 0.5, 0.0, 0.0, 0.0],
            24 / 24,
            0.92,
        ),
        (
            "two paths & adversarial",
            ["correct_1", "correct_2", "adversarial"],
            [0.5, 0.5, 0.0],
            24 / 24,
            None,
        ),
        (
            "two paths & random",
            ["correct_1", "correct_2", "random"],
            [0.5, 0.5, 0.0, 0.0, 0.0],
            24 / 24,
            None,
        ),
    ],
)
def test_paper_table(
    grid_paths,
    grid_random_walks,
    grid_report,
    case,
    names,
    weights,
    expected_accuracy,
    paper_accuracy,
) -> None:
    demos = [grid_paths[n] for n in names if n != "random"]
    if "random" in names:
        demos += grid_random_walks(0)
    result = fit(demos)
    np.testing.assert_allclose(result.weights, weights, atol=1e-12)
    assert result.diagnostics["M"] == 2.0
    measured = accuracy(result.policy)
    grid_report.append((case, result.weights, measured, paper_accuracy))
    assert measured == pytest.approx(expected_accuracy)


@pytest.mark.parametrize("seed", range(1, 11))
def test_random_walks_get_weight_zero_whatever_their_seed(
    grid_paths, grid_random_walks, seed
) -> None:
    demos = [grid_paths["correct_1"], grid_paths["correct_2"], *grid_random_walks(seed)]
    np.testing.assert_allclose(fit(demos).weights, [0.5, 0.5, 0.0, 0.0, 0.0], atol=1e-12)


def test_the_learned_policy_walks_the_optimal_eight_steps(grid_paths) -> None:
    from harness.evaluation import evaluate

    result = fit([grid_paths["correct_1"], grid_paths["correct_2"], grid_paths["adversarial"]])
    evaluation = evaluate(result.policy, plugins.get_env("gridworld"), episodes=3, seed=0)
    np.testing.assert_array_equal(evaluation.returns, [-8.0, -8.0, -8.0])


def fit_auto(demos, trust, features="task"):
    task = plugins.get_env("gridworld").task()
    options = {"M": "auto", "trust": trust, "feature_choice": features}
    return plugins.make_learner("rment", options).fit(demos, task, seed=0)


def test_cross_fitted_scores_drop_the_adversary_that_memorizing_keeps(grid_paths) -> None:
    # One-hot features memorize: in-sample the adversary beats chance at the
    # cells only it visits, so the in-sample rule keeps it. Held out, the
    # policy of the other demonstrations knows nothing there (chance) and
    # contradicts it at the cells it shares with them, so it is dropped.
    demos = [grid_paths["correct_1"], grid_paths["correct_1"], grid_paths["adversarial"]]
    in_sample = fit_auto(demos, "in-sample")
    np.testing.assert_allclose(in_sample.weights, [1 / 3, 1 / 3, 1 / 3])
    assert min(in_sample.diagnostics["scores"]) > in_sample.diagnostics["uniform_score"]
    crossfit = fit_auto(demos, "crossfit")
    np.testing.assert_allclose(crossfit.weights, [0.5, 0.5, 0.0])
    gains = crossfit.diagnostics["gains"]
    # Both copies beat chance held out by far; the adversary is below chance.
    assert gains[0] == gains[1] > 3.0 > 0.0 > gains[2]


def test_cross_fitted_rule_keeps_one_of_two_paths_that_share_no_cell(grid_paths) -> None:
    # Two optimal paths that share only the start cell (where they disagree)
    # cannot vouch for each other held out: the rule keeps one, as documented
    # in rment_plugin.trust. The paths mirror each other, so their held-out
    # gains tie to round-off and which one is kept differs between CPUs (an
    # AMD EPYC keeps the second). The in-sample rule trusts both.
    demos = [grid_paths["correct_1"], grid_paths["correct_2"]]
    crossfit = fit_auto(demos, "crossfit")
    np.testing.assert_allclose(sorted(crossfit.weights), [0.0, 1.0])
    gains = crossfit.diagnostics["gains"]
    assert max(gains) == 0.0 > min(gains)  # the kept one, alone, is scored at chance
    np.testing.assert_allclose(fit_auto(demos, "in-sample").weights, [0.5, 0.5])


def test_a_constant_feature_predicts_the_cells_no_demonstration_visits(grid_paths) -> None:
    # Default features in the grid world: one-hot cells and a constant
    # (harness.features.WithBias), chosen by held-out likelihood. The
    # constant's weights say "up or right" wherever the trusted paths go, so
    # the greedy policy is optimal in all 24 cells (one-hot alone: 20, the
    # paper's 83%), and two paths that share no cell now vouch for each
    # other held out (one-hot alone keeps one of them).
    demos = [grid_paths["correct_1"], grid_paths["correct_1"], grid_paths["adversarial"]]
    result = fit(demos, features="auto")
    assert result.diagnostics["features"] == "task+bias"
    np.testing.assert_allclose(result.weights, [0.5, 0.5, 0.0], atol=1e-12)
    assert accuracy(result.policy) == 1.0
    disjoint = fit_auto([grid_paths["correct_1"], grid_paths["correct_2"]], "crossfit", "auto")
    np.testing.assert_allclose(disjoint.weights, [0.5, 0.5])
    assert min(disjoint.diagnostics["gains"]) > 1.0
