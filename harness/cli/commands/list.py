"""``harness list``: every registered learner, corruption and environment."""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any

from harness import plugins
from harness.cli.pipe import tolerate_closed_pipe
from harness.registry import PluginInfo, PluginLoadError, Registry

HELP = "List every registered learner, corruption and environment with its distribution."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``harness list``."""
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _facts(info: PluginInfo) -> dict[str, Any]:
    return {
        "name": info.name,
        "distribution": info.distribution,
        "version": info.version,
        "entry_point": info.value,
    }


def _describe(registry: Registry, name: str) -> dict[str, Any]:
    row = _facts(registry.info(name))
    try:
        obj = registry.load(name)
    except PluginLoadError as exc:
        row["error"] = str(exc)
        return row
    if registry is plugins.envs:
        reference = obj.reference
        row.update(
            description=obj.description,
            kind=obj.kind,
            gym_id=obj.gym_id,
            horizon=obj.horizon,
            reference=None if reference is None else dataclasses.asdict(reference),
        )
    else:
        row["description"] = obj.description()
    return row


def _conflicting(name: str, infos: list[PluginInfo]) -> list[dict[str, Any]]:
    """One row per distribution registering ``name``; none is loaded, since neither is usable."""
    rows = []
    for info in infos:
        others = [i.distribution for i in infos if i is not info]
        row = _facts(info)
        row["conflict"] = others
        row["error"] = f"the name '{name}' is also registered by {', '.join(others)}"
        rows.append(row)
    return rows


def collect() -> dict[str, list[dict[str, Any]]]:
    """Describe every plugin of the three registries.

    A plugin that fails to load gets an ``error`` field; a name that several
    distributions register gets one row per distribution, each with ``conflict``
    (the other distributions) and ``error``.
    """
    sections = {
        "learners": plugins.learners,
        "corruptions": plugins.corruptions,
        "envs": plugins.envs,
    }
    listing: dict[str, list[dict[str, Any]]] = {}
    for section, registry in sections.items():
        conflicts = registry.conflicts()
        rows: list[dict[str, Any]] = []
        for name in registry.names():
            if name in conflicts:
                rows.extend(_conflicting(name, conflicts[name]))
            else:
                rows.append(_describe(registry, name))
        listing[section] = rows
    return listing


def _text(section: str, row: dict[str, Any]) -> str:
    """Return the description cell as rich markup; plugin text is escaped."""
    from rich.markup import escape

    if "conflict" in row:
        return f"[red]name conflict:[/red] {escape(row['error'])}; using it is an error"
    if "error" in row:
        return f"[red]failed to load:[/red] {escape(row['error'])}"
    text = escape(row.get("description", ""))
    if section == "envs":
        ref = row["reference"]
        if ref:
            text += f" (random {ref['random']:.1f}, expert {ref['expert']:.1f})"
        else:
            text += " [yellow](no reference returns: scores are not normalized)[/yellow]"
    return text


@tolerate_closed_pipe
def run(args: argparse.Namespace) -> int:
    """Print the registries; exit 1 if any plugin failed to load or has a conflicting name."""
    listing = collect()
    failed = any("error" in row for rows in listing.values() for row in rows)
    if args.json:
        print(json.dumps(listing, indent=2))
        return int(failed)
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    console = Console()
    for section, rows in listing.items():
        table = Table(title=section, title_justify="left")
        for column in ("name", "distribution", "description"):
            table.add_column(column)
        for row in rows:
            table.add_row(
                escape(row["name"]),
                escape(f"{row['distribution']} {row['version']}"),
                _text(section, row),
            )
        console.print(table)
    return int(failed)
