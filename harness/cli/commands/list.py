"""``harness list``: every registered learner, corruption and environment."""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any

from harness import plugins
from harness.registry import PluginLoadError, Registry

HELP = "List every registered learner, corruption and environment with its distribution."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``harness list``."""
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _describe(registry: Registry, name: str) -> dict[str, Any]:
    info = registry.info(name)
    row: dict[str, Any] = {
        "name": name,
        "distribution": info.distribution,
        "version": info.version,
        "entry_point": info.value,
    }
    try:
        obj = plugins.get_env(name) if registry is plugins.envs else registry.load(name)
    except (PluginLoadError, ValueError) as exc:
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


def collect() -> dict[str, list[dict[str, Any]]]:
    """Describe every plugin of the three registries; load failures become ``error`` fields."""
    sections = {
        "learners": plugins.learners,
        "corruptions": plugins.corruptions,
        "envs": plugins.envs,
    }
    return {key: [_describe(reg, n) for n in reg.names()] for key, reg in sections.items()}


def run(args: argparse.Namespace) -> int:
    """Print the registries; exit 1 if any plugin failed to load."""
    listing = collect()
    failed = any("error" in row for rows in listing.values() for row in rows)
    if args.json:
        print(json.dumps(listing, indent=2))
        return int(failed)
    from rich.console import Console
    from rich.table import Table

    console = Console()
    for section, rows in listing.items():
        table = Table(title=section, title_justify="left")
        for column in ("name", "distribution", "description"):
            table.add_column(column)
        for row in rows:
            text = row.get("description", "")
            if "error" in row:
                text = f"[red]failed to load:[/red] {row['error']}"
            elif section == "envs" and row["reference"]:
                ref = row["reference"]
                text += f" (random {ref['random']:.1f}, expert {ref['expert']:.1f})"
            table.add_row(row["name"], f"{row['distribution']} {row['version']}", text)
        console.print(table)
    return int(failed)
