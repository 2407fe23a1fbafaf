from __future__ import annotations

import re

import pytest

from harness import plugins
from harness.options import OptionError
from harness.registry import UnknownNameError

BUILTIN = {
    "action-flip": "ActionFlip",
    "random": "RandomRollouts",
    "random-label": "RandomLabel",
    "step-noise": "StepNoise",
    "structured-adversary": "StructuredAdversary",
}


@pytest.mark.parametrize(("name", "cls"), BUILTIN.items())
def test_builtins_load_by_name_and_know_their_name(name, cls) -> None:
    corruption = plugins.make_corruption(name)
    assert type(corruption).__name__ == cls
    assert corruption.name == name
    assert corruption.description()


def test_unknown_name_gets_the_registry_suggestion() -> None:
    with pytest.raises(
        UnknownNameError,
        match=re.escape("No corruption named 'actoin-flip'. Did you mean 'action-flip'?"),
    ):
        plugins.make_corruption("actoin-flip")


def test_unknown_option_gets_a_suggestion() -> None:
    with pytest.raises(
        OptionError,
        match=re.escape(
            "corruption 'step-noise' has no option 'pp'. Did you mean 'p'? Its options: p, scale."
        ),
    ):
        plugins.make_corruption("step-noise", {"pp": "0.1"})
