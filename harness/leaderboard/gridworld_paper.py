"""The RM-ENT paper's grid-world table (Appendix C), measured again beside the paper's numbers.

The paper runs RM-ENT on its 5x5 grid world three times: two correct
demonstrations; two correct and one adversarial; two correct and three
random. It reports the weight of each demonstration (``w_d / M``: 0.5 for
each trusted one, 0 for the others) and the accuracy of the learned policy
(100%, 83% and 92%). This module renders our measurement of the same table
from a small JSON file that the RM-ENT grid-world benchmark writes::

    {
      "command": "python benchmarks/rment_gridworld.py",
      "accuracy": "share of grid states where the greedy action is optimal",
      "experiments": [
        {"name": "correct",     "demos": ["correct", "correct"],
         "weights": [0.5, 0.5], "accuracy": 1.0},
        {"name": "adversarial", "demos": ["correct", "correct", "adversarial"],
         "weights": [0.5, 0.5, 0.0], "accuracy": 0.83},
        {"name": "random",      "demos": ["correct", "correct", "random", "random", "random"],
         "weights": [0.5, 0.5, 0.0, 0.0, 0.0], "accuracy": 0.92}
      ]
    }

``command`` is what produced the numbers, ``accuracy`` (optional) says how
accuracy was measured, and each experiment's ``name`` is one of the paper's
three (:data:`PAPER`); ``demos`` gives each demonstration's type, ``weights``
the weight RM-ENT gave it (same length) and ``accuracy`` a fraction in [0, 1].
An optional ``note`` per experiment is shown under the table.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.leaderboard.tables import markdown_table


@dataclass(frozen=True)
class PaperExperiment:
    """One experiment of the paper's grid-world table.

    Attributes:
        title: The paper's name of the experiment.
        demos: Type of each demonstration.
        weights: Weight the paper reports for each demonstration.
        accuracy: Accuracy the paper reports, as a fraction.

    """

    title: str
    demos: tuple[str, ...]
    weights: tuple[float, ...]
    accuracy: float


#: The paper's table, by experiment name.
PAPER: dict[str, PaperExperiment] = {
    "correct": PaperExperiment("Mixture of correct", ("correct", "correct"), (0.5, 0.5), 1.00),
    "adversarial": PaperExperiment(
        "Correct & adversarial",
        ("correct", "correct", "adversarial"),
        (0.5, 0.5, 0.0),
        0.83,
    ),
    "random": PaperExperiment(
        "Correct & random",
        ("correct", "correct", "random", "random", "random"),
        (0.5, 0.5, 0.0, 0.0, 0.0),
        0.92,
    ),
}


class GridworldTableError(ValueError):
    """A grid-world results file that does not have the documented format."""


def _number(value: Any, where: str, field: str, low: float, high: float) -> float:
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if not ok or math.isnan(value) or not low <= value <= high:
        raise GridworldTableError(
            f"{where}: field '{field}' must be a number in [{low:g}, {high:g}], got {value!r}."
        )
    return float(value)


def validate(document: Any, source: str) -> dict[str, Any]:
    """Check a grid-world results document and return it in canonical form.

    Args:
        document: The parsed JSON.
        source: Where it came from, for error messages.

    Raises:
        GridworldTableError: A field is missing or wrong; the message names the
            file, the experiment and the field.

    """
    if not isinstance(document, Mapping):
        kind = type(document).__name__
        raise GridworldTableError(f"{source}: expected a JSON object, got {kind}.")
    for key in ("command", "experiments"):
        if key not in document:
            raise GridworldTableError(f"{source}: missing field '{key}'.")
    if not isinstance(document["command"], str):
        raise GridworldTableError(f"{source}: field 'command' must be a string.")
    experiments = document["experiments"]
    if not isinstance(experiments, list) or not experiments:
        raise GridworldTableError(f"{source}: field 'experiments' must be a non-empty list.")
    canonical = []
    for i, experiment in enumerate(experiments):
        where = f"{source}, experiment {i + 1}"
        if not isinstance(experiment, Mapping):
            raise GridworldTableError(f"{where}: expected an object.")
        name = experiment.get("name")
        if name not in PAPER:
            raise GridworldTableError(
                f"{where}: field 'name' is {name!r}; expected one of {', '.join(PAPER)}."
            )
        where = f"{source}, experiment '{name}'"
        demos, weights = experiment.get("demos"), experiment.get("weights")
        if not isinstance(demos, list) or not all(isinstance(d, str) for d in demos) or not demos:
            raise GridworldTableError(f"{where}: field 'demos' must be a list of demo types.")
        if not isinstance(weights, list) or len(weights) != len(demos):
            raise GridworldTableError(
                f"{where}: field 'weights' must be a list of {len(demos)} numbers "
                f"(one per demonstration)."
            )
        entry = {
            "name": name,
            "demos": list(demos),
            "weights": [
                _number(w, where, f"weights[{k}]", 0.0, 1.0) for k, w in enumerate(weights)
            ],
            "accuracy": _number(experiment.get("accuracy"), where, "accuracy", 0.0, 1.0),
        }
        if "note" in experiment:
            entry["note"] = str(experiment["note"])
        canonical.append(entry)
    result: dict[str, Any] = {"command": document["command"], "experiments": canonical}
    if "accuracy" in document:
        result["accuracy"] = str(document["accuracy"])
    return result


def load(path: str | Path) -> dict[str, Any]:
    """Read and validate a grid-world results file."""
    path = Path(path)
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise GridworldTableError(f"{path}: invalid JSON: {exc}") from exc
    return validate(document, str(path))


def to_json(document: Mapping[str, Any]) -> str:
    """Return a validated document as canonical JSON text."""
    return json.dumps(document, indent=2, sort_keys=True) + "\n"


def _percent(value: float | None) -> str:
    return "—" if value is None else f"{100 * value:.0f}%"


def _weight(values: Sequence[float], k: int) -> str:
    return f"{values[k]:.2f}" if k < len(values) else "—"


def to_markdown(document: Mapping[str, Any]) -> str:
    """Render the table: each demonstration's weight and each accuracy, ours beside the paper's."""
    rows = []
    notes = []
    for experiment in document["experiments"]:
        paper = PAPER[experiment["name"]]
        for k, demo in enumerate(experiment["demos"]):
            first = k == 0
            paper_type = paper.demos[k] if k < len(paper.demos) else "—"
            rows.append(
                [
                    paper.title if first else "",
                    str(k + 1),
                    demo if demo == paper_type else f"{demo} (paper: {paper_type})",
                    _weight(experiment["weights"], k),
                    _weight(paper.weights, k),
                    _percent(experiment["accuracy"]) if first else "",
                    _percent(paper.accuracy) if first else "",
                ]
            )
        if "note" in experiment:
            notes.append(f"- {paper.title}: {experiment['note']}")
    header = [
        "experiment",
        "demo",
        "type",
        "weight (ours)",
        "weight (paper)",
        "accuracy (ours)",
        "accuracy (paper)",
    ]
    lines = [
        "# RM-ENT on the paper's grid world",
        "",
        "The table of the paper's Appendix C (weights are `w_d / M`), measured again. "
        f"Produced by `{document['command']}`.",
    ]
    if "accuracy" in document:
        lines.append(f"Accuracy: {document['accuracy']}.")
    lines += ["", markdown_table(header, rows).rstrip("\n")]
    if notes:
        lines += ["", "Notes:", "", *notes]
    return "\n".join(lines) + "\n"
