from __future__ import annotations

import hashlib
import re

import pytest

from harness.sweep.jobs import EVAL_SEED_OFFSET, Job
from harness.sweep.spec import SpecError, spec_from_mapping
from harness.sweep.suites import list_suites, load_suite


def write(tmp_path, text):
    path = tmp_path / "mine.toml"
    path.write_text(text)
    return path


def test_example_suite_jobs_share_the_clean_level_across_corruptions():
    spec = load_suite("example")
    jobs = spec.jobs()
    assert spec.name == "example" and spec.job_timeout == 300.0
    # 2 seeds x (1 clean cell + 2 corruptions x 2 levels) x 2 learners.
    assert len(jobs) == 20
    clean = [j for j in jobs if j.n_corrupted == 0]
    assert {(j.corruption, j.label, j.seed) for j in clean} == {
        ("none", label, seed) for label in ("bc", "fem") for seed in (0, 1)
    }
    assert all(j.corruption_options == {} for j in clean)
    assert [j.seed for j in jobs] == [0] * 10 + [1] * 10
    assert len({j.key for j in jobs}) == 20


def test_toml_tables_labels_options_and_env_settings(tmp_path):
    path = write(
        tmp_path,
        """
name = "mine"
envs = ["gridworld", "cartpole"]
corruptions = ["action-flip"]
n_corrupted = [0, 3]
seeds = {start = 0, stop = 3}
env_step_budget = 10

[learners.a]
learner = "sweep-fake"
sleep = 0.5

[learners.b]
learner = "sweep-fake"

[corruption_options.action-flip]
permutation = [1, 0, 3, 2]

[env_settings.cartpole]
learners = ["b"]
seeds = [7]
env_step_budget = 99
corruption_options = {action-flip = {permutation = [1, 0]}}
""",
    )
    jobs = load_suite(path).jobs()
    grid = [j for j in jobs if j.env == "gridworld"]
    cart = [j for j in jobs if j.env == "cartpole"]
    assert {(j.label, j.seed) for j in grid} == {(lb, s) for lb in "ab" for s in (0, 1, 2)} and (
        len(grid) == 12
    )
    assert {(j.label, j.seed, j.env_step_budget) for j in cart} == {("b", 7, 99)}
    a = next(j for j in grid if j.label == "a")
    assert (a.learner, a.learner_options, a.env_step_budget) == ("sweep-fake", {"sleep": 0.5}, 10)
    flipped = [j for j in jobs if j.n_corrupted == 3]
    assert {j.env: j.corruption_options["permutation"] for j in flipped} == {
        "gridworld": [1, 0, 3, 2],
        "cartpole": [1, 0],
    }
    assert all(j.share == 3 / 13 for j in flipped)
    assert jobs[0].eval_seed == EVAL_SEED_OFFSET + jobs[0].seed


def test_job_key_is_stable_and_depends_on_every_field(suite):
    job = Job("s", "gridworld", "fake", "sweep-fake", {"sleep": 0.5}, "none", {}, 3, 0, 1, 2, 0)
    canonical = (
        '{"corruption":"none","corruption_options":{},"env":"gridworld","env_step_budget":0,'
        '"eval_episodes":2,"label":"fake","learner":"sweep-fake","learner_options":'
        '{"sleep":0.5},"n_clean":3,"n_corrupted":0,"seed":1,"suite":"s"}'
    )
    assert job.key == hashlib.sha256(canonical.encode()).hexdigest()[:16] == "f045a7fae80433b6"
    assert job.describe() == "gridworld fake none 0+3 seed 1"
    others = [
        Job("s", "gridworld", "fake", "sweep-fake", {"sleep": 0.6}, "none", {}, 3, 0, 1, 2, 0),
        Job("s", "gridworld", "fake", "sweep-fake", {"sleep": 0.5}, "none", {}, 3, 0, 2, 2, 0),
        Job("s", "gridworld", "fake", "sweep-fake", {"sleep": 0.5}, "none", {}, 3, 0, 1, 3, 0),
        Job("u", "gridworld", "fake", "sweep-fake", {"sleep": 0.5}, "none", {}, 3, 0, 1, 2, 0),
    ]
    assert len({job.key, *(o.key for o in others)}) == 5


def test_option_strings_key_the_same_as_typed_values(suite):
    typed = spec_from_mapping(suite(learners={"fake": {"learner": "sweep-fake", "sleep": 0.001}}))
    flags = spec_from_mapping(suite(learners=["sweep-fake"])).with_options(
        {"sweep-fake": {"sleep": "1e-3"}}
    )
    assert [j.learner_options for j in typed.jobs()][0] == {"sleep": 0.001}
    relabelled = [
        j.key
        for j in flags.override(learners={"fake": {"learner": "sweep-fake"}})
        .with_options({"fake": {"sleep": "1e-3"}})
        .jobs()
    ]
    assert relabelled == [j.key for j in typed.jobs()]


def test_override_replaces_a_key_everywhere(suite):
    spec = spec_from_mapping(suite(env_settings={"gridworld": {"seeds": [5, 6]}}))
    assert {j.seed for j in spec.jobs()} == {5, 6}
    assert {j.seed for j in spec.override(seeds=[9], eval_episodes=None).jobs()} == {9}
    shipped = load_suite("example").override(envs=["cartpole"], seeds=[0])
    assert {(j.env, j.seed) for j in shipped.jobs()} == {("cartpole", 0)}


def test_overriding_envs_drops_the_settings_of_the_others(suite):
    spec = spec_from_mapping(
        suite(envs=["gridworld", "cartpole"], env_settings={"cartpole": {"seeds": [4]}})
    )
    assert {(j.env, j.seed) for j in spec.override(envs=["gridworld"]).jobs()} == {
        ("gridworld", 0),
        ("gridworld", 1),
    }


def test_level_zero_only_needs_no_corruption(suite):
    jobs = spec_from_mapping(suite(corruptions=[], n_corrupted=[0], seeds=[0])).jobs()
    assert [(j.corruption, j.n_corrupted) for j in jobs] == [("none", 0)]


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"seed": [0]}, "t: unknown key 'seed'. Did you mean 'seeds'?"),
        ({"n_corrupted": [0, -1]}, "'n_corrupted' must be an integer >= 0 or a non-empty list"),
        ({"eval_episodes": 0}, "'eval_episodes' must be an integer >= 1, got 0."),
        ({"job_timeout": -1}, "'job_timeout' must be a positive number, got -1."),
        ({"corruptions": []}, "'n_corrupted' has levels above 0 but 'corruptions' is empty"),
        ({"learners": {}}, "no learners; add [learners.NAME] tables or --learners."),
        (
            {"env_settings": {"gridwrld": {}}},
            "[env_settings.gridwrld] names an environment not in 'envs' ['gridworld']. "
            "Did you mean 'gridworld'?",
        ),
        (
            {"env_settings": {"gridworld": {"learners": ["fak"]}}},
            "t [env_settings.gridworld]: no learner labelled 'fak'. Did you mean 'fake'?",
        ),
        (
            {"env_settings": {"gridworld": {"name": "x"}}},
            "t [env_settings.gridworld]: unknown key 'name'.",
        ),
    ],
)
def test_invalid_suites_name_the_key(suite, changes, message):
    with pytest.raises(SpecError, match=re.escape(message)):
        spec_from_mapping(suite(**changes), source="t")


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"envs": ["gridwold"]}, "t: No environment named 'gridwold'. Did you mean 'gridworld'?"),
        (
            {"learners": {"fake": {"learner": "sweep-fake", "slep": 1}}},
            "t: learner 'fake' has no option 'slep'. Did you mean 'sleep'?",
        ),
        (
            {"learners": {"fake": {"learner": "sweep-fake", "mode": "wrong"}}},
            "t: learner 'fake' option 'mode' must be one of ['ok', 'raise', 'hang', 'die']",
        ),
        ({"corruptions": ["action-flop"]}, "t: No corruption named 'action-flop'."),
    ],
)
def test_unknown_plugins_and_options_fail_before_running(suite, changes, message):
    spec = spec_from_mapping(suite(**changes), source="t")
    with pytest.raises(SpecError, match=re.escape(message)):
        spec.jobs()


def test_finding_suites(tmp_path):
    assert "example" in list_suites()
    with pytest.raises(
        SpecError, match=re.escape("No suite named 'exampel'. Did you mean 'example'?")
    ):
        load_suite("exampel")
    with pytest.raises(SpecError, match=re.escape(f"Suite file '{tmp_path / 'no.toml'}' does not")):
        load_suite(tmp_path / "no.toml")
    bad = write(tmp_path, 'name = "x"\nenvs = [\n')
    with pytest.raises(SpecError, match=re.escape(f"{bad}: invalid TOML:")):
        load_suite(bad)


def test_the_reference_learner_is_a_suite_key_defaulting_to_the_first_learner():
    base = {"name": "s", "envs": ["gridworld"], "learners": ["bc", "rment"]}
    assert spec_from_mapping(base).reference == "bc"
    assert spec_from_mapping({**base, "reference": "rment"}).reference == "rment"
    assert load_suite("paper").reference == "rment"
    with pytest.raises(SpecError, match=re.escape("'reference' must be the registry name")):
        spec_from_mapping({**base, "reference": "fem"})
