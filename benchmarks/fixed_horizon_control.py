"""FEM and GTAL on the information-free control, with and without a fixed horizon (issue #14).

The control is the same learner fitted on demonstrations that say nothing
about the task: 10 uniform-random-policy rollouts and no clean one. On the
variable-horizon Acrobot and MountainCar, FEM and GTAL score about as well on
it as on 10 clean expert demonstrations, because their shifted reward makes
every step cost and reaching the goal ends the episode. On the fixed-horizon
twins (``seals-acrobot``, ``seals-mountaincar``) ending early is impossible,
so the control should score clearly below the clean data.

Each cell is one trial run exactly as a sweep job runs it
(:func:`harness.trial.run_trial`): ``clean`` is ``generate(spec, 10,
seed=seed)``; ``control`` is that dataset with all 10 demonstrations replaced
by the ``random`` corruption (``replace=True``, seeded by the same seed). The
paper suite's budget (``env_step_budget = 100000``), 50 greedy evaluation
episodes from the sweep's evaluation seed, learners with their defaults. No
setting is tuned here, so every seed is an evaluation seed.

Usage:
    python benchmarks/fixed_horizon_control.py                           # everything
    python benchmarks/fixed_horizon_control.py --envs seals-acrobot seals-mountaincar \\
        --seeds 0 1

Outputs in ``--out``: ``results.jsonl`` (one line per finished cell; a rerun
skips the cells already there) and ``table.md`` (normalized return, mean and
per seed, rebuilt from all the lines after every cell).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from harness import plugins
from harness.demos import generate
from harness.sweep.jobs import EVAL_SEED_OFFSET
from harness.trial import run_trial

ENVS = ("seals-acrobot", "seals-mountaincar", "acrobot", "mountaincar")
LEARNERS = ("fem", "gtal")
DATA = ("clean", "control")
N_DEMOS = 10
ENV_STEP_BUDGET = 100_000
EVAL_EPISODES = 50
OUT = Path(__file__).parent / "results" / "fixed-horizon-control"


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=list(ENVS))
    parser.add_argument("--learners", nargs="+", default=list(LEARNERS))
    parser.add_argument("--seeds", nargs="+", type=int, default=list(range(5)))
    parser.add_argument("--out", type=Path, default=OUT)
    return parser.parse_args(argv)


def dataset(spec: Any, data: str, seed: int) -> Any:
    """Return the ``clean`` or ``control`` demonstrations of one cell."""
    demos = generate(spec, N_DEMOS, seed=seed)
    if data == "control":
        random = plugins.make_corruption("random", {})
        demos = random.apply(demos, spec, N_DEMOS, seed=seed, replace=True)
        assert demos.corrupted.all()
    return demos


def run_cell(env: str, learner: str, data: str, seed: int) -> dict[str, Any]:
    """Fit, evaluate and return one cell's result line."""
    spec = plugins.get_env(env)
    demos = dataset(spec, data, seed)
    start = time.perf_counter()
    trial = run_trial(
        spec,
        plugins.make_learner(learner, {}),
        demos,
        seed=seed,
        env_step_budget=ENV_STEP_BUDGET,
        eval_episodes=EVAL_EPISODES,
        eval_seed=seed + EVAL_SEED_OFFSET,
        name=learner,
    )
    outcome = trial.outcome()
    return {
        "env": env,
        "learner": learner,
        "data": data,
        "seed": seed,
        "mean_return": outcome["mean_return"],
        "normalized_return": outcome["normalized_return"],
        "env_steps": outcome["env_steps"],
        "seconds": round(time.perf_counter() - start, 1),
    }


def read_lines(path: Path) -> list[dict[str, Any]]:
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def table(lines: list[dict[str, Any]]) -> str:
    """Return the Markdown table of ``lines``: one row per env, learner and dataset."""
    cells: dict[tuple[str, str, str], dict[int, float]] = {}
    for line in lines:
        key = (line["env"], line["learner"], line["data"])
        cells.setdefault(key, {})[line["seed"]] = line["normalized_return"]
    order = {env: i for i, env in enumerate(ENVS)}
    out = [
        "# FEM and GTAL: 10 clean expert demonstrations vs the 10-random-rollout control",
        "",
        "Command: `python benchmarks/fixed_horizon_control.py` (see its docstring).",
        f"Budget {ENV_STEP_BUDGET} env steps, {EVAL_EPISODES} greedy evaluation episodes.",
        "Normalized return (R - R_random) / (R_expert - R_random); N = seeds in the cell.",
        "",
        "| env | learner | data | N | mean | per seed |",
        "|---|---|---|---|---|---|",
    ]
    for env, learner, data in sorted(cells, key=lambda k: (order.get(k[0], 99), k[1], k[2])):
        by_seed = cells[env, learner, data]
        values = [by_seed[s] for s in sorted(by_seed)]
        per_seed = ", ".join(f"{s}: {by_seed[s]:.2f}" for s in sorted(by_seed))
        out.append(
            f"| {env} | {learner} | {data} | {len(values)} | {np.mean(values):.2f} | {per_seed} |"
        )
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    results = args.out / "results.jsonl"
    done = {(r["env"], r["learner"], r["data"], r["seed"]) for r in read_lines(results)}
    for seed in args.seeds:
        for env in args.envs:
            for learner in args.learners:
                for data in DATA:
                    if (env, learner, data, seed) in done:
                        continue
                    line = run_cell(env, learner, data, seed)
                    with results.open("a") as f:
                        f.write(json.dumps(line) + "\n")
                    (args.out / "table.md").write_text(table(read_lines(results)))
                    print(json.dumps(line), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
