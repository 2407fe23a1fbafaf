"""The README's example plugin (a learner, a corruption, an environment) works as written.

The Python blocks of the "Writing a ..." sections that start with a
``# my_plugin/MODULE.py`` line become the package, and their TOML blocks its
entry points and package data; the package is installed as a distribution on
sys.path and used through the registries, like any third party's.
"""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from harness import plugins
from harness.cli import main
from harness.demos import generate
from harness.evaluation import evaluate
from harness.registry import PluginLoadError

README = Path(__file__).resolve().parents[2] / "README.md"
SECTIONS = ("Writing a learner", "Writing a corruption", "Writing an environment")


def readme_blocks() -> tuple[dict[str, str], dict]:
    """Return the example modules by dotted name, and the merged TOML of the sections."""
    text = README.read_text()
    modules: dict[str, str] = {}
    toml: dict = {}
    for title in SECTIONS:
        body = text.split(f"\n## {title}\n", 1)[1].split("\n## ", 1)[0]
        for lang, code in re.findall(r"```(\w+)\n(.*?)```", body, flags=re.S):
            first = code.splitlines()[0]
            if lang == "python" and (match := re.fullmatch(r"# (my_plugin/\w+)\.py", first)):
                modules[match[1].replace("/", ".")] = code
            elif lang == "toml":
                for key, value in tomllib.loads(code).items():
                    _merge(toml.setdefault(key, {}), value)
    return modules, toml


def _merge(into: dict, new: dict) -> None:
    for key, value in new.items():
        if isinstance(value, dict):
            _merge(into.setdefault(key, {}), value)
        else:
            into[key] = value


@pytest.fixture
def my_plugin(install, tmp_path: Path) -> Path:
    modules, toml = readme_blocks()
    entry_points = toml["project"]["entry-points"]
    install("my-plugin", entry_points, modules)
    return tmp_path / "my_plugin"


def test_readme_has_the_three_examples() -> None:
    modules, toml = readme_blocks()
    assert sorted(modules) == ["my_plugin.envs", "my_plugin.majority", "my_plugin.shift"]
    assert toml["tool"]["setuptools"]["package-data"] == {"my_plugin": ["references.json"]}
    assert {group: sorted(eps) for group, eps in toml["project"]["entry-points"].items()} == {
        "harness.learners": ["majority"],
        "harness.corruptions": ["shift"],
        "harness.envs": ["short-cartpole"],
    }


def test_the_example_environment_learner_and_corruption_work(my_plugin: Path, capsys) -> None:
    spec = plugins.get_env("short-cartpole")
    expert = evaluate(spec.load_expert(0), spec, episodes=3, seed=0, deterministic=True)
    assert expert.returns.tolist() == [200.0, 200.0, 200.0]

    demos = generate(spec, 3, seed=0)
    shifted = plugins.make_corruption("shift").apply(demos, spec, 2, seed=0)
    assert shifted.corrupted.tolist() == [False, False, False, True, True]
    assert shifted.sources[3:] == ("shift", "shift")
    record = shifted.corruptions[-1]
    assert (record.name, record.options, record.changed_fraction) == (
        "shift",
        {"offset": 1},
        (1.0, 1.0),
    )

    learner = plugins.make_learner("majority", {"tie_break": "highest"})
    result = learner.fit(list(shifted.trajectories), spec.task(), seed=0)
    acts = np.concatenate([t.acts for t in shifted.trajectories])
    counts = np.bincount(acts, minlength=2)
    expected = 1 if counts[1] >= counts[0] else 0
    assert result.policy.predict(np.zeros((2, 4)))[0].tolist() == [expected, expected]

    # Reference returns go into the plugin's own package, where its spec reads them.
    args = ["expert", "references", "--env", "short-cartpole", "--episodes", "3"]
    assert main(args) == 0
    table = json.loads((my_plugin / "references.json").read_text())
    assert table["short-cartpole"]["expert"] == 200.0

    assert main(["describe", "shift"]) == 0
    assert "  offset: int = 1\n      Added to every action, modulo" in capsys.readouterr().out


def test_a_corruption_registered_under_another_name_is_an_error(install) -> None:
    modules, _ = readme_blocks()
    install(
        "my-plugin",
        {"harness.corruptions": {"shift-by-one": "my_plugin.shift:ShiftActions"}},
        modules,
    )
    with pytest.raises(PluginLoadError, match=re.escape("it declares the name 'shift'")):
        plugins.make_corruption("shift-by-one")
