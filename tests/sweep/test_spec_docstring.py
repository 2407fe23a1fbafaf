"""The suite-file example in the docstring of harness.sweep.spec is a valid suite."""

from __future__ import annotations

import textwrap
import tomllib
from collections import Counter

from harness.sweep import spec as spec_module


def documented_example() -> str:
    """Return the TOML block that follows "Suite file format" in the module docstring."""
    doc = spec_module.__doc__
    start = doc.index("::\n", doc.index("Suite file format")) + 3
    lines = []
    for line in doc[start:].splitlines():
        if line and not line.startswith(" "):
            break
        lines.append(line)
    return textwrap.dedent("\n".join(lines))


def test_the_documented_suite_parses_and_builds_its_jobs() -> None:
    raw = tomllib.loads(documented_example())
    suite = spec_module.spec_from_mapping(raw, source="harness.sweep.spec docstring")
    jobs = suite.jobs()
    # gridworld: 2 learners x (1 clean level + 2 corruptions x 2 levels) x 3 seeds = 30;
    # cartpole: only fem, so 15.
    assert Counter((job.env, job.label) for job in jobs) == {
        ("gridworld", "fem"): 15,
        ("gridworld", "rment-m10"): 15,
        ("cartpole", "fem"): 15,
    }
    rment = next(job for job in jobs if job.label == "rment-m10")
    assert (rment.learner, dict(rment.learner_options)) == ("rment", {"M": 10})
    noisy = next(job for job in jobs if job.corruption == "step-noise")
    assert dict(noisy.corruption_options) == {"p": 0.3}
    assert {job.env_step_budget for job in jobs if job.env == "cartpole"} == {100000}
