"""The shipped benchmark suites: their grids are what the leaderboards promise."""

from __future__ import annotations

from collections import Counter

import pytest

from harness.sweep.suites import load_suite


def _shares(jobs) -> list[float]:
    return sorted({round(job.share, 4) for job in jobs})


def test_quick_is_two_envs_seven_learners_three_levels_two_seeds() -> None:
    jobs = load_suite("quick").jobs()
    assert len(jobs) == 140
    assert Counter(j.env for j in jobs) == {"gridworld": 70, "mountaincar": 70}
    assert set(Counter(j.learner for j in jobs).values()) == {20}
    assert {j.corruption for j in jobs} == {"none", "action-flip", "random"}
    # Shares 0 and 0.5 are measured, so every robustness score is defined.
    assert _shares(jobs) == [0.0, 0.3333, 0.5]
    assert {j.seed for j in jobs} == {0, 1}
    budgets = {(j.env, j.learner): j.env_step_budget for j in jobs}
    assert budgets[("mountaincar", "fem")] == 10_000


def test_paper_is_the_papers_grid() -> None:
    jobs = load_suite("paper").jobs()
    assert len(jobs) == 2280
    assert {j.env for j in jobs} == {"gridworld", "mountaincar", "acrobot"}
    assert {j.learner for j in jobs} == {"rment", "bc", "fem", "gtal", "rpil", "ileed", "bcnd"}
    # RM-ENT as shipped (M from the data) and as the paper runs it (M given).
    rment = {j.label: dict(j.learner_options) for j in jobs if j.learner == "rment"}
    assert rment == {"rment": {}, "rment-m10": {"M": 10}}
    assert {j.corruption for j in jobs} == {"none", "action-flip", "random", "structured-adversary"}
    assert {j.n_clean for j in jobs} == {10}
    assert sorted({j.n_corrupted for j in jobs}) == [0, 2, 4, 6, 8, 10, 15]
    assert len({j.seed for j in jobs}) >= 5
    assert {j.eval_episodes for j in jobs} == {50}


@pytest.mark.parametrize("suite", ["quick", "paper"])
def test_every_job_of_a_suite_is_distinct(suite) -> None:
    jobs = load_suite(suite).jobs()
    assert len({j.key for j in jobs}) == len(jobs)


def test_full_extends_paper() -> None:
    paper, full = load_suite("paper").jobs(), load_suite("full").jobs()
    assert {j.label for j in full} == {j.label for j in paper}
    assert {j.env for j in full} >= {j.env for j in paper} | {"cartpole", "lunarlander"}
    assert {j.corruption for j in full} >= {j.corruption for j in paper} | {
        "random-label",
        "step-noise",
    }
    assert {j.corruption for j in full if j.env == "simple-spread"} == {"none", "traitor"}


def test_robust_is_fixed_horizon_with_controls_for_every_learner() -> None:
    jobs = load_suite("robust").jobs()
    assert len(jobs) == 6400
    assert {j.env for j in jobs} == {
        "seals-mountaincar", "seals-cartpole", "seals-acrobot", "lunarlander", "gridworld",
    }  # fmt: skip
    labels = {"rment", "rment-m10", "bc", "fem", "gtal", "rpil", "ileed", "bcnd"}
    assert {j.label for j in jobs} == labels
    assert {j.corruption for j in jobs if j.n_clean} == {
        "none", "action-flip", "random", "structured-adversary", "random-label", "step-noise",
    }  # fmt: skip
    controls = [j for j in jobs if j.n_clean == 0]
    # One per label, env and seed: 10 random rollouts and nothing else.
    assert len(controls) == 8 * 5 * 5
    assert {(j.corruption, j.n_corrupted) for j in controls} == {("random", 10)}
    assert Counter(j.label for j in controls) == dict.fromkeys(labels, 25)
    # FEM and GTAL split the grid world's short budget into 20 policy iterations.
    assert {
        dict(j.learner_options).get("min_iterations") for j in jobs if j.learner in ("fem", "gtal")
    } == {20}


def test_continuous_is_box_tasks_with_the_issues_cells() -> None:
    everything = load_suite("continuous").jobs()
    assert len(everything) == 2040
    controls = [j for j in everything if j.is_control]
    # One information-free control per environment, label and seed.
    assert len(controls) == 4 * 6 * 5
    assert {(j.n_clean, j.n_corrupted, j.corruption) for j in controls} == {(0, 10, "random")}
    jobs = [j for j in everything if not j.is_control]
    assert len(jobs) == 1920
    assert {j.env for j in jobs} == {
        "pendulum", "mountaincar-continuous", "lunarlander-continuous", "hopper",
    }  # fmt: skip
    assert {j.corruption for j in jobs if j.n_corrupted} == {
        "action-flip", "random-label", "step-noise",
    }  # fmt: skip
    assert sorted({j.n_corrupted for j in jobs}) == [0, 2, 4, 6, 8, 10]
    assert {j.label for j in jobs} == {"rment", "rment-m10", "bc", "bcnd", "fem", "gtal"}
    rment = {dict(j.learner_options).get("feature_choice") for j in jobs if j.learner == "rment"}
    assert rment == {"auto"}
    assert len({j.seed for j in jobs}) == 5
    assert len({j.key for j in everything}) == len(everything)
