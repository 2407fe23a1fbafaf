"""Reference returns of a plugin's environment: shipped, measured into its package, warned about."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import NamedTuple

import pytest

from harness import ReferenceReturns, plugins
from harness.cli import main
from harness.cli.warnings import warn_missing
from harness.envs import references

ENV_MODULE = """
    import numpy as np
    from harness import EnvSpec


    class PushLeft:
        def predict(self, observation, state=None, episode_start=None, deterministic=False):
            return np.zeros(len(observation), dtype=np.int64), state


    def push_left(spec, seed):
        return PushLeft()


    SPEC = EnvSpec(
        name="{name}",
        gym_id="CartPole-v1",
        horizon=20,
        description="CartPole cut at 20 steps.",
        expert="{package}.env:push_left",
        reference_package="{package}",
    )
"""


class PluginEnv(NamedTuple):
    name: str
    folder: Path


@pytest.fixture
def plugin_env(install, tmp_path: Path, request: pytest.FixtureRequest) -> PluginEnv:
    """Install a plugin environment whose spec names its own package for references.

    Each test gets its own package, since reference tables are cached by package.
    """
    tag = re.sub(r"\W", "_", request.node.name)[5:40]
    name, package = f"tiny-{tag.replace('_', '-')}", f"tinyenv_{tag}"
    install(
        package.replace("_", "-"),
        {"harness.envs": {name: f"{package}.env:SPEC"}},
        {f"{package}.env": ENV_MODULE.format(name=name, package=package)},
    )
    return PluginEnv(name, tmp_path / package)


def test_a_plugin_ships_its_references(plugin_env: PluginEnv) -> None:
    entry = {"random": 9.5, "expert": 20.0, "episodes": 100, "seed": 0}
    (plugin_env.folder / "references.json").write_text(json.dumps({plugin_env.name: entry}))
    assert plugins.get_env(plugin_env.name).reference == ReferenceReturns(**entry)


def test_measured_references_go_to_the_plugin_package(plugin_env: PluginEnv, capsys) -> None:
    builtin = references.references_path().read_bytes()
    args = ["expert", "references", "--env", plugin_env.name, "--episodes", "2"]

    assert main(args) == 0

    written = plugin_env.folder / "references.json"
    assert f"to {written}" in capsys.readouterr().out
    table = references.read(written)
    # Pushing left from CartPole's start drops the pole within ten steps, as
    # random play does within the 20-step horizon; both are measured, not zero.
    assert list(table) == [plugin_env.name]
    assert table[plugin_env.name].episodes == 2
    assert 0 < table[plugin_env.name].expert <= 20
    assert 0 < table[plugin_env.name].random <= 20
    assert references.references_path().read_bytes() == builtin


def test_unknown_env_is_a_one_line_error(capsys) -> None:
    assert main(["expert", "references", "--env", "cartpoel"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(
        "harness expert references: error: No environment named 'cartpoel'. "
        "Did you mean 'cartpole'?"
    )
    assert err.count("\n") == 1


def test_fit_and_run_warn_about_an_env_without_references(plugin_env: PluginEnv, capsys, tmp_path):
    expected = (
        f"warning: environment '{plugin_env.name}' has no reference returns (no entry in "
        f"references.json of package 'tinyenv_"
    )
    run = ["run", "--envs", plugin_env.name, "--learners", "bc", "--dry-run"]
    assert main([*run, "--store", str(tmp_path / "s.sqlite")]) == 0
    assert capsys.readouterr().err.startswith(expected)

    assert main(["fit", "bc", "--env", plugin_env.name, "--demos", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith(expected)
    assert err[0].endswith(
        f"measure them with `harness expert references --env {plugin_env.name}`."
    )
    assert err[1].startswith("harness fit: error:")


def test_builtin_envs_have_references_and_no_warning(capsys) -> None:
    assert warn_missing(["gridworld", "simple-spread", "not-registered"]) == []
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ({"random": 1.0, "expert": 2.0, "episodes": 1}, "lacks field(s) seed"),
        (
            {"random": 1.0, "expert": 2.0, "episodes": 1, "seed": 0, "mean": 3},
            "has unknown field(s) mean",
        ),
    ],
)
def test_a_malformed_references_file_names_the_env_and_field(tmp_path, entry, message) -> None:
    path = tmp_path / "references.json"
    path.write_text(json.dumps({"my-env": entry}))
    with pytest.raises(ValueError, match=re.escape(f"{path}: the entry of 'my-env' {message}")):
        references.read(path)


def test_list_marks_an_env_without_references(plugin_env: PluginEnv, capsys, monkeypatch) -> None:
    monkeypatch.setenv("COLUMNS", "250")
    assert main(["list"]) == 0
    line = next(line for line in capsys.readouterr().out.splitlines() if plugin_env.name in line)
    assert "CartPole cut at 20 steps. (no reference returns: scores are not normalized)" in line
