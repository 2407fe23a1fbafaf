"""``harness describe NAME``: a learner's, corruption's or environment's options, documented.

A learner or corruption lists the fields of its ``Options`` dataclass with
their types, defaults and the text its Google-style docstring gives them under
``Attributes:``; an environment lists the fields of its spec with their values.
These are the keys ``--opt KEY=VALUE`` and a suite's tables accept.
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import json
import sys
import types
import typing
from typing import Any

from harness.cli.pipe import tolerate_closed_pipe

HELP = "Show a learner's, corruption's or environment's options: types, defaults and docs."

#: Registry attribute of :mod:`harness.plugins` per kind, in lookup order.
KINDS = {"learner": "learners", "corruption": "corruptions", "env": "envs"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``harness describe``."""
    parser.add_argument("name", help="registry name, as `harness list` shows it")
    parser.add_argument(
        "--kind", choices=sorted(KINDS), help="which registry, when several hold NAME"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def attribute_docs(cls: type) -> dict[str, str]:
    """Return the ``Attributes:`` entries of the Google-style docstrings of ``cls`` and its bases.

    An entry is ``name: text`` at the section's first indentation; more
    indented lines continue it. A subclass's entry wins over its base's.
    """
    docs: dict[str, str] = {}
    for klass in reversed(inspect.getmro(cls)):
        lines = inspect.cleandoc(klass.__dict__.get("__doc__") or "").splitlines()
        if "Attributes:" not in (line.strip() for line in lines):
            continue
        start = [line.strip() for line in lines].index("Attributes:") + 1
        indent, current = None, None
        for line in lines[start:]:
            if not line.strip():
                continue
            depth = len(line) - len(line.lstrip())
            if indent is None:
                indent = depth
            if depth < indent:  # the next section
                break
            name, sep, text = line.strip().partition(":")
            if depth == indent and sep and name.isidentifier():
                current = name
                docs[current] = text.strip()
            elif current is not None:
                docs[current] = f"{docs[current]} {line.strip()}".strip()
    return docs


def type_name(hint: Any) -> str:
    """Return a short readable name of a type hint (``int | None``, ``tuple[int, ...]``)."""
    if isinstance(hint, type) and not typing.get_args(hint):
        return "None" if hint is type(None) else hint.__name__
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        return " | ".join(type_name(a) for a in args)
    if origin is typing.Literal:
        return " | ".join(repr(a) for a in args)
    if origin is not None:
        inner = ", ".join("..." if a is Ellipsis else type_name(a) for a in args)
        return f"{getattr(origin, '__name__', str(origin))}[{inner}]"
    return str(hint).replace("typing.", "")


def _default(field: dataclasses.Field) -> Any:
    if field.default is not dataclasses.MISSING:
        return field.default
    if field.default_factory is not dataclasses.MISSING:
        return field.default_factory()
    return None


def _jsonable(value: Any) -> Any:
    return json.loads(json.dumps(value, default=repr))


def describe(kind: str, name: str) -> dict[str, Any]:
    """Return what ``harness describe`` shows of the plugin ``name`` of registry ``kind``.

    Raises:
        harness.registry.RegistryError: Unknown, ambiguous or broken plugin.

    """
    from harness import plugins

    registry = getattr(plugins, KINDS[kind])
    info = registry.info(name)
    obj = registry.load(name)
    result: dict[str, Any] = {
        "kind": kind,
        "name": name,
        "distribution": info.distribution,
        "version": info.version,
        "entry_point": info.value,
    }
    if kind == "env":
        cls, value_key = type(obj), "value"
        result["description"] = obj.description
    else:
        cls, value_key = obj.Options, "default"
        result["description"] = obj.description()
        result["options_class"] = cls.__name__
    hints = typing.get_type_hints(cls) if dataclasses.is_dataclass(cls) else {}
    docs = attribute_docs(cls)
    fields = dataclasses.fields(cls) if dataclasses.is_dataclass(cls) else ()
    result["options"] = []
    for f in fields:
        value = getattr(obj, f.name) if kind == "env" else _default(f)
        result["options"].append(
            {
                "name": f.name,
                "type": type_name(hints.get(f.name, Any)),
                value_key: _jsonable(value),
                "repr": repr(value),
                "doc": docs.get(f.name, ""),
            }
        )
    return result


def _kind_of(name: str) -> str:
    """Return the one kind whose registry holds ``name``."""
    import difflib

    from harness import plugins
    from harness.registry import UnknownNameError

    kinds = [kind for kind, attr in KINDS.items() if name in getattr(plugins, attr)]
    if len(kinds) > 1:
        raise ValueError(f"'{name}' names a {' and a '.join(kinds)}; choose one with --kind.")
    if not kinds:
        known = sorted({n for attr in KINDS.values() for n in getattr(plugins, attr).names()})
        close = difflib.get_close_matches(name, known, n=1)
        hint = f" Did you mean '{close[0]}'?" if close else ""
        raise UnknownNameError(
            f"No learner, corruption or environment named '{name}'.{hint} "
            f"Run `harness list` to see them all."
        )
    return kinds[0]


def _text(result: dict[str, Any]) -> str:
    import textwrap

    lines = [
        f"{result['kind']} '{result['name']}' from {result['distribution']} "
        f"{result['version']} ({result['entry_point']})",
        result["description"],
        "",
    ]
    if result["kind"] == "env":
        lines.append("fields of its spec:")
    elif result["options"]:
        lines.append(f"options ({result['options_class']}; set with --opt KEY=VALUE):")
    else:
        lines.append("no options")
    for option in result["options"]:
        lines.append(f"  {option['name']}: {option['type']} = {option['repr']}")
        if option["doc"]:
            lines += textwrap.wrap(
                option["doc"], width=88, initial_indent=" " * 6, subsequent_indent=" " * 6
            )
    return "\n".join(lines)


@tolerate_closed_pipe
def run(args: argparse.Namespace) -> int:
    """Print the description; exit 2 for an unknown, ambiguous or broken name."""
    from harness.registry import RegistryError

    try:
        result = describe(args.kind or _kind_of(args.name), args.name)
    except (RegistryError, ValueError) as exc:
        print(f"harness describe: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        for option in result["options"]:
            del option["repr"]
        print(json.dumps(result, indent=2))
    else:
        print(_text(result))
    return 0
