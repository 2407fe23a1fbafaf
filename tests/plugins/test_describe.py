"""``harness describe``: options with types, defaults and docs from the Attributes section."""

from __future__ import annotations

import json
from dataclasses import dataclass

from harness.cli import main
from harness.cli.commands.describe import attribute_docs, type_name

PLUGIN = """
    from dataclasses import dataclass
    from typing import Literal

    from harness import Learner


    @dataclass(frozen=True)
    class TinyOptions:
        '''Options of tiny.

        Attributes:
            rate: Step size; large values
                diverge.
            mode: How to [bold]pick[/bold] the action.
            sizes: Layer widths.

        Raises:
            nothing: not an attribute.

        '''

        rate: float = 0.5
        mode: Literal["greedy", "sampled"] = "greedy"
        sizes: tuple[int, ...] = (8, 8)
        seed: int | None = None


    class Tiny(Learner):
        '''A tiny learner.'''

        Options = TinyOptions

        def _fit(self, demos, task, *, seed):
            raise AssertionError("not called")
"""


def test_attribute_docs_join_continuations_and_stop_at_the_next_section() -> None:
    @dataclass
    class Base:
        """Base.

        Attributes:
            a: From the base.
            b: Overridden.
        """

    class Child(Base):
        """Child.

        Attributes:
            b: From the child,
                on two lines.

        Args:
            c: not an attribute.
        """

    assert attribute_docs(Child) == {"a": "From the base.", "b": "From the child, on two lines."}


def test_type_names_are_short() -> None:
    assert type_name(int | None) == "int | None"
    assert type_name(tuple[int, ...]) == "tuple[int, ...]"
    assert type_name(dict[str, float]) == "dict[str, float]"


def test_describe_a_plugin_learner(install, capsys) -> None:
    install("tiny-plugin", {"harness.learners": {"tiny": "tinyplug:Tiny"}}, {"tinyplug": PLUGIN})

    assert main(["describe", "tiny"]) == 0
    assert capsys.readouterr().out == (
        "learner 'tiny' from tiny-plugin 1.0 (tinyplug:Tiny)\n"
        "A tiny learner.\n"
        "\n"
        "options (TinyOptions; set with --opt KEY=VALUE):\n"
        "  rate: float = 0.5\n"
        "      Step size; large values diverge.\n"
        "  mode: 'greedy' | 'sampled' = 'greedy'\n"
        "      How to [bold]pick[/bold] the action.\n"
        "  sizes: tuple[int, ...] = (8, 8)\n"
        "      Layer widths.\n"
        "  seed: int | None = None\n"
    )

    assert main(["describe", "tiny", "--json"]) == 0
    options = json.loads(capsys.readouterr().out)["options"]
    assert options[2] == {
        "name": "sizes",
        "type": "tuple[int, ...]",
        "default": [8, 8],
        "doc": "Layer widths.",
    }


def test_describe_an_env_shows_its_values(capsys) -> None:
    assert main(["describe", "gridworld", "--json"]) == 0
    fields = {f["name"]: f for f in json.loads(capsys.readouterr().out)["options"]}
    assert fields["horizon"] == {
        "name": "horizon",
        "type": "int",
        "value": 25,
        "doc": "Episode step limit (the ``TimeLimit`` applied).",
    }
    assert fields["episode_end"]["value"] == "success"


def test_unknown_and_ambiguous_names_are_one_line_errors(install, capsys) -> None:
    assert main(["describe", "step-nosie"]) == 2
    assert capsys.readouterr().err == (
        "harness describe: error: No learner, corruption or environment named 'step-nosie'. "
        "Did you mean 'step-noise'? Run `harness list` to see them all.\n"
    )
    install("tiny-plugin", {"harness.learners": {"random": "tinyplug:Tiny"}}, {"tinyplug": PLUGIN})
    assert main(["describe", "random"]) == 2
    assert capsys.readouterr().err == (
        "harness describe: error: 'random' names a learner and a corruption; "
        "choose one with --kind.\n"
    )
    assert main(["describe", "random", "--kind", "learner"]) == 0
