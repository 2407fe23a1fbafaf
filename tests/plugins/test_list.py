"""``harness list``: a name conflict is listed, not fatal; plugin text is shown verbatim."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from harness import plugins
from harness.cli import main
from harness.registry import DuplicateNameError

LEARNERS = "harness.learners"

BRACKETS = """
    from harness import Learner

    class Copier(Learner):
        '''Copies acts[t] from [bold]the demonstrations[/bold].'''

        def _fit(self, demos, task, *, seed):
            raise AssertionError("not called")
"""


def test_a_second_bc_is_listed_twice_and_only_bc_fails(install, capsys) -> None:
    install("fake-b", {LEARNERS: {"bc": "fakeplug_b:Copier"}}, {"fakeplug_b": BRACKETS})

    assert main(["list", "--json"]) == 1
    learners = json.loads(capsys.readouterr().out)["learners"]
    bc = [row for row in learners if row["name"] == "bc"]
    assert [(row["distribution"], row["conflict"]) for row in bc] == [
        ("fake-b", ["robust-il-harness"]),
        ("robust-il-harness", ["fake-b"]),
    ]
    others = {row["name"]: row for row in learners if row["name"] != "bc"}
    assert sorted(others) == ["bcnd", "fem", "gtal", "ileed", "rment", "rpil"]
    assert not any("error" in row for row in others.values())

    assert plugins.make_learner("rment").options is not None
    with pytest.raises(DuplicateNameError, match="by distribution 'fake-b'.*'robust-il-harness'"):
        plugins.make_learner("bc")


def test_table_marks_the_conflict_and_escapes_plugin_text(install, capsys, monkeypatch) -> None:
    monkeypatch.setenv("COLUMNS", "250")
    install(
        "fake-c",
        {LEARNERS: {"bc": "fakeplug_c:Copier", "copier": "fakeplug_c:Copier"}},
        {"fakeplug_c": BRACKETS},
    )
    assert main(["list"]) == 1
    out = capsys.readouterr().out
    assert "Copies acts[t] from [bold]the demonstrations[/bold]." in out
    assert "name conflict: the name 'bc' is also registered by robust-il-harness" in out
    assert "name conflict: the name 'bc' is also registered by fake-c" in out


RUN_CLI = "import sys; from harness.cli import main; sys.exit(main(sys.argv[1:]))"


def test_closed_stdout_ends_without_a_traceback() -> None:
    read, write = os.pipe()
    os.close(read)  # the reader is gone before anything is written, as after `| head`
    try:
        done = subprocess.run(
            [sys.executable, "-c", RUN_CLI, "list", "--json"],
            stdout=write,
            stderr=subprocess.PIPE,
            text=True,
            timeout=300,
        )
    finally:
        os.close(write)
    assert done.stderr == ""
    assert done.returncode == 1
