"""Typed plugin options from KEY=VALUE strings."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal

import pytest

from harness.options import OptionError, build_options, parse_assignments


@dataclass(frozen=True)
class Opts:
    lr: float = 1e-3
    steps: int = 10
    greedy: bool = False
    m: int | float | Literal["auto"] = "auto"
    perm: tuple[int, ...] | None = None


def test_strings_are_converted_to_field_types() -> None:
    values = parse_assignments(["lr=0.5", "steps=3", "greedy=true", "m=4", "perm=[1, 0]"])
    opts = build_options(Opts, values, owner="learner 'x'")
    assert opts == Opts(lr=0.5, steps=3, greedy=True, m=4, perm=(1, 0))


def test_union_tries_each_member_in_order() -> None:
    assert build_options(Opts, {"m": "0.8"}, owner="x").m == 0.8
    assert build_options(Opts, {"m": "auto"}, owner="x").m == "auto"
    assert build_options(Opts, {"perm": "none"}, owner="x").perm is None


def test_unknown_option_suggests_the_closest_field() -> None:
    expected = "learner 'x' has no option 'stpes'. Did you mean 'steps'?"
    with pytest.raises(OptionError, match=re.escape(expected)):
        build_options(Opts, {"stpes": "3"}, owner="learner 'x'")


def test_bad_value_names_the_option_and_the_type() -> None:
    with pytest.raises(
        OptionError, match=re.escape("learner 'x' option 'steps' expects int, got 'ten'.")
    ):
        build_options(Opts, {"steps": "ten"}, owner="learner 'x'")


def test_pair_without_equals_is_rejected() -> None:
    with pytest.raises(OptionError, match=re.escape("Option 'lr' is not of the form KEY=VALUE.")):
        parse_assignments(["lr"])
