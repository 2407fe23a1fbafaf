"""The suite option ``control``: one information-free control job per learner, env and seed."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest
from rich.console import Console

from harness.sweep.jobs import Job
from harness.sweep.runner import run_sweep
from harness.sweep.spec import SpecError, spec_from_mapping
from harness.sweep.store import read_rows
from harness.sweep.worker import run_job


def fixed_suite(**changes):
    """Two envs, two learners (one with options), two corruptions, two n_clean, env overrides."""
    raw = {
        "name": "fixed",
        "envs": ["gridworld", "mountaincar"],
        "corruptions": ["action-flip", "random"],
        "n_clean": [3, 5],
        "n_corrupted": [0, 2],
        "seeds": [0, 1],
        "eval_episodes": 2,
        "env_step_budget": 100,
        "learners": {"bc": {}, "fem-fast": {"learner": "fem", "steps_per_iteration": 50}},
        "env_settings": {"mountaincar": {"learners": ["bc"], "seeds": [1]}},
    }
    raw.update(changes)
    return raw


# The keys of fixed_suite()'s jobs, in order, computed by the sweep code before the
# `control` option existed (commit b0506f9): a suite without controls keeps them.
KEYS_BEFORE_CONTROLS = [
    "6a1897e0b3ab0128",  # gridworld bc none 0+3 seed 0
    "3b6293266ad820a0",  # gridworld fem-fast none 0+3 seed 0
    "3397d2b9a01ef451",  # gridworld bc none 0+5 seed 0
    "9d799a53af34e85b",  # gridworld fem-fast none 0+5 seed 0
    "447a3872afa4d2a8",  # gridworld bc action-flip 2+3 seed 0
    "90e3bb2f1060070a",  # gridworld fem-fast action-flip 2+3 seed 0
    "53e3ad47f6e7fd78",  # gridworld bc action-flip 2+5 seed 0
    "c799d5f289e040b1",  # gridworld fem-fast action-flip 2+5 seed 0
    "7e61809f1957fe76",  # gridworld bc random 2+3 seed 0
    "8ab5603f8b28495d",  # gridworld fem-fast random 2+3 seed 0
    "29312ca8623b4745",  # gridworld bc random 2+5 seed 0
    "0db698443b1e0cac",  # gridworld fem-fast random 2+5 seed 0
    "bb2f209755f60c3f",  # gridworld bc none 0+3 seed 1
    "50771bc0a7d8d201",  # gridworld fem-fast none 0+3 seed 1
    "19614d13dc6f4daa",  # gridworld bc none 0+5 seed 1
    "1dc0dd29d500a904",  # gridworld fem-fast none 0+5 seed 1
    "92865d5f8cbfc7f0",  # gridworld bc action-flip 2+3 seed 1
    "169b1a4863036724",  # gridworld fem-fast action-flip 2+3 seed 1
    "85adb4068633c1f1",  # gridworld bc action-flip 2+5 seed 1
    "9173fbd7f64a6e39",  # gridworld fem-fast action-flip 2+5 seed 1
    "50d8c19e3f76c00f",  # gridworld bc random 2+3 seed 1
    "e0c4bcb007ad1610",  # gridworld fem-fast random 2+3 seed 1
    "26c4617fc05df961",  # gridworld bc random 2+5 seed 1
    "d46d9e69e7a76122",  # gridworld fem-fast random 2+5 seed 1
    "aa2c44dbd0c59481",  # mountaincar bc none 0+3 seed 1
    "d39a32e3b4016ceb",  # mountaincar bc none 0+5 seed 1
    "5c2125f41d3c7a8d",  # mountaincar bc action-flip 2+3 seed 1
    "8931deb7875cf628",  # mountaincar bc action-flip 2+5 seed 1
    "c32fc43fca62856d",  # mountaincar bc random 2+3 seed 1
    "735b949c8c1c1761",  # mountaincar bc random 2+5 seed 1
]


@pytest.mark.parametrize("changes", [{}, {"control": False}, {"control_rollouts": 4}])
def test_a_suite_without_controls_keeps_its_jobs_and_keys(changes):
    jobs = spec_from_mapping(fixed_suite(**changes)).jobs()
    assert [job.key for job in jobs] == KEYS_BEFORE_CONTROLS
    assert not any(job.is_control for job in jobs)


def test_controls_add_one_job_per_learner_env_and_seed_and_nothing_else():
    plain = spec_from_mapping(fixed_suite()).jobs()
    jobs = spec_from_mapping(fixed_suite(control=True)).jobs()
    controls = [job for job in jobs if job.is_control]
    assert [job for job in jobs if not job.is_control] == plain
    # gridworld: 2 learners x 2 seeds; mountaincar: bc x seed 1. Not one per n_clean.
    assert [(j.env, j.label, j.seed) for j in controls] == [
        ("gridworld", "bc", 0),
        ("gridworld", "fem-fast", 0),
        ("gridworld", "bc", 1),
        ("gridworld", "fem-fast", 1),
        ("mountaincar", "bc", 1),
    ]
    fem = next(j for j in controls if j.label == "fem-fast")
    assert fem == Job(
        suite="fixed",
        env="gridworld",
        label="fem-fast",
        learner="fem",
        learner_options={"steps_per_iteration": 50},
        corruption="random",
        corruption_options={},
        n_clean=0,
        n_corrupted=10,
        seed=0,
        eval_episodes=2,
        env_step_budget=100,
    )
    assert {(j.corruption, j.n_clean, j.n_corrupted, j.share) for j in controls} == {
        ("random", 0, 10, 1.0)
    }
    assert len({j.key for j in jobs}) == len(jobs) == 35
    # Seed-major like every other job: a seed's controls come before the next seed.
    assert [j.seed for j in jobs] == sorted(j.seed for j in jobs)
    assert fem.describe() == "gridworld fem-fast control (10 random) seed 0"


def test_control_rollouts_and_per_env_settings():
    raw = fixed_suite(control=True, control_rollouts=4)
    raw["env_settings"]["mountaincar"]["control"] = False
    controls = [j for j in spec_from_mapping(raw).jobs() if j.is_control]
    assert {(j.env, j.n_corrupted) for j in controls} == {("gridworld", 4)}
    assert len(controls) == 4


def test_override_turns_controls_on_and_off_everywhere():
    raw = fixed_suite()
    raw["env_settings"]["mountaincar"]["control"] = True
    spec = spec_from_mapping(raw)
    assert [j.env for j in spec.jobs() if j.is_control] == ["mountaincar"]
    assert len([j for j in spec.override(control=True).jobs() if j.is_control]) == 5
    assert [j.key for j in spec.override(control=False).jobs()] == KEYS_BEFORE_CONTROLS


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"control": "yes"}, "'control' must be true or false, got 'yes'."),
        ({"control": 1}, "'control' must be true or false, got 1."),
        ({"control_rollouts": 0}, "'control_rollouts' must be an integer >= 1, got 0."),
        ({"controls": True}, "unknown key 'controls'. Did you mean 'control'?"),
    ],
)
def test_bad_control_settings_are_refused(changes, message):
    with pytest.raises(SpecError, match=re.escape(message)):
        spec_from_mapping(fixed_suite(**changes))


def test_run_flags_set_the_control_keys():
    from harness.cli import build_parser
    from harness.cli.commands.run import build_spec

    parser = build_parser()
    base = ["run", "--envs", "gridworld", "--learners", "bc", "--seeds", "0-2"]
    spec = build_spec(parser.parse_args([*base, "--control", "--control-rollouts", "3"]))
    assert [(j.n_corrupted, j.seed) for j in spec.jobs() if j.is_control] == [
        (3, 0),
        (3, 1),
        (3, 2),
    ]
    spec = build_spec(parser.parse_args([*base, "--no-control"]))
    assert not any(j.is_control for j in spec.jobs())


def _captured_demos(job, monkeypatch):
    """The demonstrations the worker makes for ``job`` (the trial is stopped before fitting)."""
    seen = []

    def capture(spec, learner, demos, **kwargs):
        seen.append(demos)
        raise RuntimeError("stop")

    monkeypatch.setattr("harness.trial.run_trial", capture)
    run_job(job)
    return seen[0]


def test_a_control_is_the_random_corruptions_rollouts_alone(monkeypatch):
    jobs = spec_from_mapping(
        fixed_suite(n_clean=3, n_corrupted=[0, 10], corruptions=["random"], control=True)
    ).jobs()
    control = next(j for j in jobs if j.is_control and j.label == "bc" and j.seed == 0)
    random = next(
        j
        for j in jobs
        if j.corruption == "random" and j.label == "bc" and j.seed == 0 and j.n_clean
    )
    demos = _captured_demos(control, monkeypatch)
    corrupted = _captured_demos(random, monkeypatch)
    assert len(demos) == 10 and demos.corrupted.all()
    assert demos.sources == ("random",) * 10
    added = corrupted.trajectories[3:]
    assert len(added) == 10
    for ours, theirs in zip(demos.trajectories, added, strict=True):
        np.testing.assert_array_equal(ours.obs, theirs.obs)
        np.testing.assert_array_equal(ours.acts, theirs.acts)


def test_a_control_job_runs_through_the_sweep_into_the_store(tmp_path, suite):
    spec = spec_from_mapping(
        suite(seeds=[0], n_corrupted=[0], control=True, control_rollouts=3, eval_episodes=3)
    )
    store = tmp_path / "s.sqlite"
    console = Console(file=io.StringIO(), width=200)
    summary = run_sweep(spec, store, workers=1, console=console, progress=False)
    assert (summary.total, summary.ok, summary.failed) == (2, 2, 0)
    rows = read_rows(store)
    control = next(r for r in rows if r["n_clean"] == 0)
    assert control["job_key"] == next(j.key for j in spec.jobs() if j.is_control)
    assert (control["status"], control["corruption"], control["n_corrupted"]) == ("ok", "random", 3)
    assert (control["share"], control["corrupted_labels"]) == (1.0, [True, True, True])
    assert len(control["weights"]) == 3 and len(control["episode_returns"]) == 3
    assert np.isfinite(control["normalized_return"])
    again = run_sweep(spec, store, workers=1, console=console, progress=False)
    assert (again.skipped, again.ok) == (2, 0)
