"""The paper's grid-world table, rendered from the RM-ENT benchmark's JSON."""

from __future__ import annotations

import json
import re

import pytest

from harness.leaderboard import gridworld_paper
from harness.leaderboard.gridworld_paper import GridworldTableError


def _document() -> dict:
    return {
        "command": "python benchmarks/rment_gridworld.py",
        "accuracy": "share of states whose greedy action is optimal",
        "experiments": [
            {
                "name": "correct",
                "demos": ["correct", "correct"],
                "weights": [0.5, 0.5],
                "accuracy": 1.0,
            },
            {
                "name": "adversarial",
                "demos": ["correct", "correct", "adversarial"],
                "weights": [0.5, 0.5, 0.0],
                "accuracy": 0.84,
                "note": "ties broken by demonstration order",
            },
        ],
    }


def test_table_puts_our_numbers_beside_the_papers() -> None:
    text = gridworld_paper.to_markdown(gridworld_paper.validate(_document(), "g.json"))
    assert "Produced by `python benchmarks/rment_gridworld.py`." in text
    assert "| Mixture of correct | 1 | correct | 0.50 | 0.50 | 100% | 100% |" in text
    assert "| Correct & adversarial | 1 | correct | 0.50 | 0.50 | 84% | 83% |" in text
    assert "|  | 3 | adversarial | 0.00 | 0.00 |  |  |" in text
    assert "- Correct & adversarial: ties broken by demonstration order" in text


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
    ],
)
def test_errors_name_file_experiment_and_field(change, message) -> None:
    document = _document()
    change(document)
    with pytest.raises(GridworldTableError, match=re.escape(message)):
        gridworld_paper.validate(document, "g.json")
