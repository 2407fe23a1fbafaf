"""The paper's grid-world table: its three accuracies, and its rendering from JSON."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from rment_plugin import gridworld_paper
from rment_plugin.gridworld_paper import GridworldTableError


def _document() -> dict:
    return {
        "command": "python benchmarks/rment_gridworld.py",
        "experiments": [
            {
                "name": "correct",
                "demos": ["correct", "correct"],
                "weights": [0.5, 0.5],
                "accuracy": 1.0,
                "accuracy_visited": 1.0,
                "accuracy_uniform_ties": 0.8125,
                "visited_cells": 15,
                "tied_cells": 10,
            },
            {
                "name": "adversarial",
                "demos": ["correct", "correct", "adversarial"],
                "weights": [0.5, 0.5, 0.0],
                "accuracy": 0.84,
                "accuracy_visited": 0.5,
                "accuracy_uniform_ties": 0.625,
                "visited_cells": 8,
                "tied_cells": 16,
                "note": "ties broken by demonstration order",
            },
        ],
    }


def test_three_accuracies_of_a_constructed_policy() -> None:
    probabilities = [
        [0.7, 0.1, 0.1, 0.1],  # greedy 0, optimal {0}: right, no tie
        [0.25, 0.25, 0.25, 0.25],  # all tied, optimal {1}: action 0 wrong, uniform 1/4
        [0.4, 0.4, 0.1, 0.1],  # tied {0, 1}, both optimal: right either way
        [0.1, 0.45, 0.45, 0.0],  # tied {1, 2}, optimal {2}: action 1 wrong, uniform 1/2
    ]
    optimal = np.zeros((4, 4), dtype=bool)
    optimal[[0, 1, 2, 2, 3], [0, 1, 0, 1, 2]] = True
    visited = [True, True, False, True]
    assert gridworld_paper.accuracies(probabilities, optimal, visited) == {
        "accuracy": 2 / 4,
        "accuracy_visited": 1 / 3,
        "accuracy_uniform_ties": (1 + 1 / 4 + 1 + 1 / 2) / 4,
        "visited_cells": 3,
        "tied_cells": 3,
    }


def test_accuracies_reject_mismatched_shapes_and_no_visited_cell() -> None:
    optimal = np.eye(4, dtype=bool)
    with pytest.raises(ValueError, match=re.escape("must describe the same (N, |A|) cells")):
        gridworld_paper.accuracies(np.full((3, 4), 0.25), optimal, [True] * 4)
    with pytest.raises(ValueError, match="No cell is visited"):
        gridworld_paper.accuracies(np.full((4, 4), 0.25), optimal, [False] * 4)


def test_table_puts_our_numbers_beside_the_papers() -> None:
    text = gridworld_paper.to_markdown(gridworld_paper.validate(_document(), "g.json"))
    assert "Produced by `python benchmarks/rment_gridworld.py`." in text
    assert (
        "| Mixture of correct | 1 | correct | 0.50 | 0.50 | 100.0% | 100.0% | 81.2% | 100% "
        "| 15 / 10 |" in text
    )
    assert (
        "| Correct & adversarial | 1 | correct | 0.50 | 0.50 | 84.0% | 50.0% | 62.5% | 83% "
        "| 8 / 16 |" in text
    )
    assert "|  | 3 | adversarial | 0.00 | 0.00 |  |  |  |  |  |" in text
    assert "- Correct & adversarial: ties broken by demonstration order" in text


def test_table_names_the_accuracy_closest_to_the_papers() -> None:
    document = gridworld_paper.validate(_document(), "g.json")
    # Only the first experiment's 100% matches (84% and 50% miss 83%); ties go to the first.
    assert gridworld_paper.closest_accuracy(document) == ("accuracy", 1)
    document["experiments"][1]["accuracy_visited"] = 0.83
    assert gridworld_paper.closest_accuracy(document) == ("accuracy_visited", 2)
    text = gridworld_paper.to_markdown(document)
    assert (
        "correspond most likely to *visited cells*: it rounds to the paper's percent in 2" in text
    )


def test_a_different_demo_set_is_flagged() -> None:
    document = _document()
    document["experiments"][0]["demos"] = ["correct", "random", "random"]
    document["experiments"][0]["weights"] = [1.0, 0.0, 0.0]
    text = gridworld_paper.to_markdown(gridworld_paper.validate(document, "g.json"))
    assert "| random (paper: correct) | 0.00 | 0.50 |" in text
    assert "| random (paper: —) | 0.00 | — |" in text


def test_canonical_json_round_trips(tmp_path) -> None:
    path = tmp_path / "g.json"
    path.write_text(json.dumps(_document()))
    loaded = gridworld_paper.load(path)
    assert json.loads(gridworld_paper.to_json(loaded)) == loaded
    assert gridworld_paper.to_json(loaded) == gridworld_paper.to_json(gridworld_paper.load(path))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.pop("command"), "g.json: missing field 'command'."),
        (
            lambda d: d["experiments"][0].update(name="mixed"),
            "g.json, experiment 1: field 'name' is 'mixed'; expected one of correct, adversarial",
        ),
        (
            lambda d: d["experiments"][1].update(weights=[0.5, 0.5]),
            "g.json, experiment 'adversarial': field 'weights' must be a list of 3 numbers",
        ),
        (
            lambda d: d["experiments"][1].update(accuracy=83),
            "g.json, experiment 'adversarial': field 'accuracy' must be a number in [0, 1], "
            "got 83.",
        ),
        (
            lambda d: d["experiments"][0]["weights"].__setitem__(1, "half"),
            "g.json, experiment 'correct': field 'weights[1]' must be a number in [0, 1]",
        ),
        (
            lambda d: d["experiments"][0].pop("accuracy_uniform_ties"),
            "g.json, experiment 'correct': field 'accuracy_uniform_ties' must be a number in "
            "[0, 1], got None.",
        ),
        (
            lambda d: d["experiments"][0].update(tied_cells=2.5),
            "g.json, experiment 'correct': field 'tied_cells' must be a count >= 0, got 2.5.",
        ),
    ],
)
def test_errors_name_file_experiment_and_field(change, message) -> None:
    document = _document()
    change(document)
    with pytest.raises(GridworldTableError, match=re.escape(message)):
        gridworld_paper.validate(document, "g.json")
