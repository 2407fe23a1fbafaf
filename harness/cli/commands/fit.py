"""``harness fit``: fit one registered learner on a dataset directory and evaluate it."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from harness.options import parse_assignments

HELP = "Fit a registered learner on a demonstration dataset; print weights, detection and return."

_EPILOG = """\
examples:
  harness fit rment --env mountaincar --demos data/mc-flip4
  harness fit rment --env mountaincar --demos data/mc-flip4 --opt M=10 --json
  harness fit gtal --env acrobot --demos data/acro --env-step-budget 1500000

Detection metrics score "weight 0" against the dataset's ground-truth
"corrupted" labels; they are printed for learners that weight demonstrations.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``harness fit``."""
    parser.epilog = _EPILOG
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("learner", metavar="LEARNER", help="registry name of the learner")
    parser.add_argument("--env", required=True, help="registry name of the environment")
    parser.add_argument(
        "--demos", required=True, type=Path, metavar="DIR", help="dataset directory"
    )
    parser.add_argument(
        "--opt",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a learner option; repeatable",
    )
    parser.add_argument(
        "--eval-episodes",
        type=int,
        default=50,
        metavar="N",
        help="greedy evaluation episodes (default: 50; 0 skips the evaluation)",
    )
    parser.add_argument(
        "--env-step-budget",
        type=int,
        default=0,
        metavar="N",
        help="environment steps an interactive learner (fem, gtal) may take (default: 0)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the fit and the evaluation")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--no-checksums",
        action="store_true",
        help="read DIR even if its meta.json lists no checksums (still as data only)",
    )


def fit_and_evaluate(args: argparse.Namespace) -> dict[str, Any]:
    """Load the data, run the trial (:func:`harness.trial.run_trial`) and return the report.

    Raises:
        ValueError: An unknown option, a malformed dataset or a dataset of another
            environment (the message names the file, trajectory and field).
        harness.registry.RegistryError: An unknown or broken learner or environment.
        harness.trial.BudgetExceededError: The learner overran ``--env-step-budget``.

    """
    from harness import demos as demos_io
    from harness import plugins
    from harness.options import options_as_dict
    from harness.trial import run_trial

    spec = plugins.get_env(args.env)
    learner = plugins.make_learner(args.learner, parse_assignments(args.opt))
    dataset = demos_io.load(args.demos, spec, verify=not args.no_checksums)
    trial = run_trial(
        spec,
        learner,
        dataset,
        seed=args.seed,
        env_step_budget=args.env_step_budget,
        eval_episodes=args.eval_episodes,
        eval_seed=args.seed,
        name=args.learner,
    )
    return {
        "learner": args.learner,
        "learner_options": options_as_dict(learner.options),
        "env": args.env,
        "demos": str(args.demos),
        "seed": args.seed,
        "n_demos": len(dataset),
        "corrupted": dataset.corrupted.tolist(),
        "sources": list(dataset.sources),
        **trial.outcome(),
        "eval_episodes": args.eval_episodes,
        "diagnostics": json.loads(json.dumps(dict(trial.fit.diagnostics), default=str)),
    }


def _print_report(report: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    weights = report["weights"]
    if weights is not None:
        scores = report["diagnostics"].get("scores")
        table = Table(title=f"{report['learner']} weights", title_justify="left")
        for column in ("demo", "source", "corrupted", "weight"):
            table.add_column(column, justify="right" if column in ("demo", "weight") else "left")
        if scores is not None:
            table.add_column("score c_d", justify="right")
        for i, weight in enumerate(weights):
            row = [str(i), report["sources"][i], str(report["corrupted"][i]), f"{weight:.4f}"]
            if scores is not None:
                row.append(f"{scores[i]:.4f}")
            table.add_row(*row)
        console.print(table)

    def fmt(value: float | None, spec: str = ".3f") -> str:
        return "n/a" if value is None else format(value, spec)

    lines = [
        f"learner     {report['learner']} on {report['env']}, {report['n_demos']} demonstrations "
        f"from {report['demos']}, seed {report['seed']}",
    ]
    if weights is not None:
        lines.append(
            f"detection   precision {fmt(report['precision'])}  recall {fmt(report['recall'])}  "
            f"AUROC {fmt(report['auroc'])}"
        )
    lines.append(f"fit         {report['fit_seconds']:.3f} s, {report['env_steps']} env steps")
    if report["eval_episodes"] > 0:
        lines.append(
            f"return      {fmt(report['mean_return'], '.2f')} mean over "
            f"{report['eval_episodes']} episodes, normalized {fmt(report['normalized_return'])}"
        )
    for line in lines:
        console.print(line, highlight=False)


def run(args: argparse.Namespace) -> int:
    """Fit, evaluate and print; exit 2 on a usage or data error."""
    from harness.cli.warnings import warn_missing
    from harness.registry import RegistryError
    from harness.trial import BudgetExceededError

    warn_missing([args.env])
    try:
        report = fit_and_evaluate(args)
    except (RegistryError, ValueError, BudgetExceededError) as exc:
        # OptionError and DatasetError are ValueErrors; their messages say what to fix.
        print(f"harness fit: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(report))
    else:
        _print_report(report)
    return 0
