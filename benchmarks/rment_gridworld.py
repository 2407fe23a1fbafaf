"""The RM-ENT paper's grid-world table (Appendix C), measured again (issues #4 and #7).

Runs RM-ENT with the paper's M = 2 and its one-hot cell features
(``feature_choice = "task"``; RM-ENT's default adds a constant feature in the
grid world, which predicts the cells no trusted demonstration visits) on its
three demonstration sets, built as
the table lists them: two correct paths; correct path 1 twice plus the
adversarial path; correct path 2 twice plus three random walks (seed 0).
Prints the weights (``w_d / M``) and the accuracy three ways (all 24
non-goal cells with ties to action 0, the cells the correct demonstrations
visit, all cells with uniformly random ties; see
:mod:`rment_plugin.gridworld_paper`) beside the paper's, and writes them as
JSON and the Markdown table rendered from it.

Usage:
    python benchmarks/rment_gridworld.py     # writes leaderboards/paper/gridworld_paper.json
    python benchmarks/rment_gridworld.py --out other.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from harness import plugins
from harness.envs import gridworld
from rment_plugin import gridworld_paper
from rment_plugin.gridworld_paper import ACCURACIES, PAPER

# The paper's table: which correct path each experiment repeats, and what it adds.
CASES = {
    "correct": (["correct_1", "correct_2"], 0),
    "adversarial": (["correct_1", "correct_1", "adversarial"], 0),
    "random": (["correct_2", "correct_2"], 3),
}
NOTES = {
    "random": "the paper does not publish its random walks; ours are seeded (--seed), so "
    "this row's cells and accuracies need not match the paper's.",
}
CELLS = np.array([cell for cell in range(gridworld.N_STATES) if cell != gridworld.GOAL])


def measure(seed: int = 0) -> list[dict]:
    """Fit RM-ENT (M = 2) on each of the paper's cases; return the experiments' records."""
    paths = gridworld.paper_paths()
    task = plugins.get_env("gridworld").task()
    rng = np.random.default_rng(seed)
    experiments = []
    for name, (kinds, n_random) in CASES.items():
        demos = [paths[k] for k in kinds] + [gridworld.random_walk(rng) for _ in range(n_random)]
        learner = plugins.make_learner("rment", {"M": 2, "feature_choice": "task"})
        result = learner.fit(demos, task, seed=seed)
        visited = np.isin(CELLS, np.concatenate([paths[k].obs for k in kinds]))
        measured = gridworld_paper.accuracies(
            result.policy.action_probabilities(CELLS), gridworld.optimal_actions()[CELLS], visited
        )
        experiments.append(
            {
                "name": name,
                "demos": [k.split("_")[0] for k in kinds] + ["random"] * n_random,
                "weights": [round(float(w), 6) for w in result.weights],
                **{k: round(v, 6) if k in ACCURACIES else v for k, v in measured.items()},
                **({"note": NOTES[name]} if name in NOTES else {}),
            }
        )
    return experiments


def main() -> None:
    """Measure, print and write the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("leaderboards/paper/gridworld_paper.json"))
    parser.add_argument("--seed", type=int, default=0, help="seed of the random walks and the fit")
    args = parser.parse_args()
    experiments = measure(args.seed)
    columns = "".join(f"{name:>9}" for name in ("ties->0", "visited", "uniform", "paper"))
    print(f"{'experiment':24} {'weights':30}{columns}")
    for experiment in experiments:
        paper = PAPER[experiment["name"]]
        weights = ", ".join(f"{w:.2f}" for w in experiment["weights"])
        measured = "".join(f"{experiment[key]:9.1%}" for key in ACCURACIES)
        print(f"{paper.title:24} {weights:30}{measured}{paper.accuracy:9.0%}")
    document = {"command": "python benchmarks/rment_gridworld.py", "experiments": experiments}
    document = gridworld_paper.validate(document, str(args.out))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(gridworld_paper.to_json(document))
    markdown = args.out.with_suffix(".md")
    markdown.write_text(gridworld_paper.to_markdown(document))
    print(f"Wrote {args.out} and {markdown}")


if __name__ == "__main__":
    main()
