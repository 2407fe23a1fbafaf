"""The RM-ENT paper's grid-world table (Appendix C), measured again beside the paper's numbers.

The paper runs RM-ENT on its 5x5 grid world three times: two correct
demonstrations; two correct and one adversarial; two correct and three
random. It reports the weight of each demonstration (``w_d / M``: 0.5 for
each trusted one, 0 for the others) and the accuracy of the learned policy
(100%, 83% and 92%) without saying how accuracy is counted.

Cells that no trusted demonstration visits carry no information, and there a
maximum-entropy policy is uniform: its greedy action is a tie. So this module
measures accuracy three ways (:func:`accuracies`), all over the 24 non-goal
cells' optimal-action sets:

* ``accuracy``: share of all cells whose greedy action is optimal, ties going
  to the lowest action index (0, "up", optimal in 20 of the 24 cells);
* ``accuracy_visited``: the same share over the cells the correct
  demonstrations visit;
* ``accuracy_uniform_ties``: the expected share over all cells when ties are
  broken uniformly at random (a tied cell counts the share of its tied
  actions that are optimal).

It renders them beside the paper's numbers from a small JSON file that
``benchmarks/rment_gridworld.py`` writes::

    {
      "command": "python benchmarks/rment_gridworld.py",
      "experiments": [
        {"name": "adversarial", "demos": ["correct", "correct", "adversarial"],
         "weights": [0.5, 0.5, 0.0], "accuracy": 0.833333,
         "accuracy_visited": 1.0, "accuracy_uniform_ties": 0.625,
         "visited_cells": 8, "tied_cells": 16},
        ...
      ]
    }

``command`` is what produced the numbers; each experiment's ``name`` is one
of the paper's three (:data:`PAPER`); ``demos`` gives each demonstration's
type, ``weights`` the weight RM-ENT gave it (same length); the accuracies are
fractions in [0, 1]; ``visited_cells`` and ``tied_cells`` count the cells
visited by the correct demonstrations and the cells whose greedy action is a
tie. An optional ``note`` per experiment is shown under the table.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from harness.leaderboard.tables import markdown_table

#: Probabilities within this of a row's maximum count as tied for the greedy action.
TIE_TOLERANCE = 1e-6
#: The three accuracies, in the table's order, with their column titles.
ACCURACIES = {
    "accuracy": "all cells, ties to action 0",
    "accuracy_visited": "visited cells",
    "accuracy_uniform_ties": "all cells, uniform ties",
}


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


def accuracies(
    probabilities: np.ndarray, optimal: np.ndarray, visited: np.ndarray
) -> dict[str, float | int]:
    """Measure a policy's accuracy the three ways of the table.

    Args:
        probabilities: ``pi(a | s)`` of the cells scored, shape ``(N, |A|)``.
        optimal: Mask of each cell's optimal actions, shape ``(N, |A|)``.
        visited: Mask of the cells the correct demonstrations visit, shape ``(N,)``.

    Returns:
        ``accuracy``, ``accuracy_visited`` and ``accuracy_uniform_ties`` (see
        the module docstring), and the counts ``visited_cells`` and ``tied_cells``.

    Raises:
        ValueError: The shapes disagree, or no cell is visited.

    """
    probabilities = np.asarray(probabilities, dtype=np.float64)
    optimal = np.asarray(optimal, dtype=bool)
    visited = np.asarray(visited, dtype=bool)
    if probabilities.shape != optimal.shape or visited.shape != probabilities.shape[:1]:
        raise ValueError(
            f"probabilities {probabilities.shape}, optimal {optimal.shape} and visited "
            f"{visited.shape} must describe the same (N, |A|) cells."
        )
    if not visited.any():
        raise ValueError("No cell is visited: accuracy over visited cells is undefined.")
    rows = np.arange(len(probabilities))
    first = optimal[rows, probabilities.argmax(axis=1)]
    tied = probabilities >= probabilities.max(axis=1, keepdims=True) - TIE_TOLERANCE
    uniform = (tied & optimal).sum(axis=1) / tied.sum(axis=1)
    return {
        "accuracy": float(first.mean()),
        "accuracy_visited": float(first[visited].mean()),
        "accuracy_uniform_ties": float(uniform.mean()),
        "visited_cells": int(visited.sum()),
        "tied_cells": int((tied.sum(axis=1) > 1).sum()),
    }


def _number(value: Any, where: str, field: str, low: float, high: float) -> float:
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if not ok or math.isnan(value) or not low <= value <= high:
        raise GridworldTableError(
            f"{where}: field '{field}' must be a number in [{low:g}, {high:g}], got {value!r}."
        )
    return float(value)


def _count(value: Any, where: str, field: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise GridworldTableError(f"{where}: field '{field}' must be a count >= 0, got {value!r}.")
    return value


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
            **{key: _number(experiment.get(key), where, key, 0.0, 1.0) for key in ACCURACIES},
            **{
                key: _count(experiment.get(key), where, key)
                for key in ("visited_cells", "tied_cells")
            },
        }
        if "note" in experiment:
            entry["note"] = str(experiment["note"])
        canonical.append(entry)
    return {"command": document["command"], "experiments": canonical}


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
    return "—" if value is None else f"{100 * value:.1f}%"


def _weight(values: Sequence[float], k: int) -> str:
    return f"{values[k]:.2f}" if k < len(values) else "—"


def closest_accuracy(document: Mapping[str, Any]) -> tuple[str, int]:
    """Return the accuracy that matches the paper's most often, and in how many experiments.

    An accuracy matches when it rounds to the paper's whole percent; ties go to
    the first of :data:`ACCURACIES`.
    """

    def matches(key: str) -> int:
        return sum(
            round(100 * e[key]) == round(100 * PAPER[e["name"]].accuracy)
            for e in document["experiments"]
        )

    best = max(ACCURACIES, key=matches)
    return best, matches(best)


def to_markdown(document: Mapping[str, Any]) -> str:
    """Render the table: each demonstration's weight and the accuracies, ours beside the paper's."""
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
                    *(_percent(experiment[key]) if first else "" for key in ACCURACIES),
                    f"{100 * paper.accuracy:.0f}%" if first else "",
                    f"{experiment['visited_cells']} / {experiment['tied_cells']}" if first else "",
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
        *(f"accuracy: {title}" for title in ACCURACIES.values()),
        "accuracy (paper)",
        "cells visited / tied",
    ]
    closest, matched = closest_accuracy(document)
    lines = [
        "# RM-ENT on the paper's grid world",
        "",
        "The table of the paper's Appendix C (weights are `w_d / M`), measured again. "
        f"Produced by `{document['command']}`.",
        "",
        "Accuracy is a share of the 24 non-goal cells, counted three ways, because the paper "
        "does not say how it counts: where no trusted demonstration passes, RM-ENT's policy "
        "is uniform and its greedy action is a tie. *All cells, ties to action 0* breaks "
        "ties to the lowest action index (0 = up, optimal in 20 of the 24 cells); *visited "
        "cells* counts only the cells the correct demonstrations visit; *all cells, uniform "
        "ties* is the expected share when ties are broken uniformly at random. The last "
        "column counts the cells the correct demonstrations visit and the cells whose "
        "greedy action is a tie.",
        "",
        markdown_table(header, rows).rstrip("\n"),
        "",
        f"The paper's accuracies correspond most likely to *{ACCURACIES[closest]}*: it rounds "
        f"to the paper's percent in {matched} of the {len(document['experiments'])} "
        "experiments.",
    ]
    if notes:
        lines += ["", "Notes:", "", *notes]
    return "\n".join(lines) + "\n"
