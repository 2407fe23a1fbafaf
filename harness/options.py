"""Typed options for learners and corruptions, given as dataclasses.

A plugin declares its hyperparameters as a frozen dataclass (one documented
field each, CleanRL style). Users set them from the command line or a sweep
file as ``KEY=VALUE`` strings; :func:`build_options` turns those into the
dataclass, converting each value to the field's type and rejecting unknown
keys with a suggestion, non-finite numbers (``nan``, ``inf``), booleans given
for numbers, and text for fields that hold objects (a feature map).
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

OptionsT = TypeVar("OptionsT")


class OptionError(ValueError):
    """An option that the plugin does not have, or a value of the wrong type."""


def parse_assignments(pairs: list[str] | tuple[str, ...]) -> dict[str, str]:
    """Split ``["key=value", ...]`` into a dict, with an error for a pair without '='."""
    result: dict[str, str] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise OptionError(f"Option '{pair}' is not of the form KEY=VALUE.")
        result[key.strip()] = value.strip()
    return result


def _type_name(annotation: Any) -> str:
    return getattr(annotation, "__name__", str(annotation))


def _checked(owner: str, name: str, annotation: Any, value: Any) -> Any:
    """Check a value given as data (a TOML number or list), not as a string."""
    if annotation in (int, float) and isinstance(value, bool):
        raise OptionError(f"{owner} option '{name}' expects {annotation.__name__}, got {value}.")
    if isinstance(value, float) and not math.isfinite(value):
        raise OptionError(f"{owner} option '{name}' must be a finite number, got {value}.")
    if isinstance(value, list | tuple):
        for item in value:
            _checked(owner, name, None, item)
    return value


def _convert(owner: str, name: str, annotation: Any, value: Any) -> Any:
    if not isinstance(value, str):
        return _checked(owner, name, annotation, value)
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin in (typing.Union, types.UnionType):
        if value.lower() == "none" and type(None) in args:
            return None
        last: Exception | None = None
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(owner, name, arg, value)
            except OptionError as exc:
                last = exc
        raise OptionError(str(last))
    if origin is typing.Literal:
        if value in args:
            return value
        raise OptionError(f"{owner} option '{name}' must be one of {list(args)}, got '{value}'.")
    settable = annotation in (bool, int, float, str, tuple, list, dict) or origin in (
        tuple,
        list,
        dict,
    )
    if not settable:
        # An object option (a feature map, say) has no text form: json.loads("1")
        # would hand the plugin a number where it expects the object.
        raise OptionError(
            f"{owner} option '{name}' takes a {_type_name(annotation)} object, which can be "
            f"set from Python only, not from the command line or a suite file; got '{value}'."
        )
    try:
        if annotation is bool:
            lowered = value.lower()
            if lowered in ("1", "true", "yes", "on"):
                return True
            if lowered in ("0", "false", "no", "off"):
                return False
            raise ValueError(value)
        if annotation in (int, float, str):
            converted = annotation(value)
        elif origin in (tuple, list) or annotation in (tuple, list):
            parsed = json.loads(value)
            if not isinstance(parsed, list):
                raise TypeError(value)
            converted = tuple(parsed) if (origin or annotation) is tuple else list(parsed)
        else:
            converted = json.loads(value)
            if not isinstance(converted, dict):
                raise TypeError(value)
    except (ValueError, TypeError) as exc:
        raise OptionError(
            f"{owner} option '{name}' expects {_type_name(annotation)}, got '{value}'."
        ) from exc
    return _checked(owner, name, annotation, converted)


def build_options(cls: type[OptionsT], values: Mapping[str, Any] | None, *, owner: str) -> OptionsT:
    """Build the options dataclass ``cls`` from a mapping of overrides.

    Args:
        cls: A dataclass whose fields all have defaults.
        values: Overrides; string values are converted to the field's type.
        owner: Name used in error messages, e.g. ``"learner 'bc'"``.

    Raises:
        OptionError: A key is not a field of ``cls`` (the message lists the
            fields and suggests the closest) or a value does not convert.

    """
    values = dict(values or {})
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(values) - set(fields))
    if unknown:
        name = unknown[0]
        message = f"{owner} has no option '{name}'."
        close = difflib.get_close_matches(name, list(fields), n=1)
        if close:
            message += f" Did you mean '{close[0]}'?"
        message += f" Its options: {', '.join(sorted(fields)) or '(none)'}."
        raise OptionError(message)
    converted = {k: _convert(owner, k, hints[k], v) for k, v in values.items()}
    return cls(**converted)


def options_as_dict(options: Any) -> dict[str, Any]:
    """Return a JSON-friendly dict of an options dataclass (tuples become lists)."""
    return json.loads(json.dumps(dataclasses.asdict(options), default=str))


@dataclass(frozen=True)
class NoOptions:
    """Options of a learner that has none."""
