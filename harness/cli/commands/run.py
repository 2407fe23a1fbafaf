"""``harness run``: run a sweep (a suite, or one given by flags) into a results store."""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from harness.cli.arguments import integer, positive_seconds
from harness.options import OptionError, parse_assignments

if TYPE_CHECKING:
    from harness.sweep.jobs import Job

HELP = "Run a sweep of benchmark jobs into a SQLite results store, resuming where it stopped."

_EPILOG = """\
examples:
  harness run --suite quick
  harness run --suite my-suite.toml --store results/mine.sqlite --workers 2
  harness run --envs gridworld --learners rment,bc --corruptions action-flip \\
      --levels 0,2,4 --seeds 0-4 --opt rment.M=auto --control
  harness run --suite paper --executor ray --ray-address auto --job-timeout 1800

Running the same command again skips the jobs already in the store.
"""


def _names(text: str) -> list[str]:
    return [part.strip() for part in text.split(",") if part.strip()]


def _integers(text: str) -> list[int]:
    """Parse ``"0,2,4"`` and inclusive ranges ``"0-4"`` into a list of integers."""
    values: list[int] = []
    for part in _names(text):
        low, dash, high = part.partition("-")
        try:
            values.extend(range(int(low), int(high) + 1) if dash else [int(part)])
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"'{text}' is not a list of integers like 0,2,4 or a range like 0-4."
            ) from None
    return values


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``harness run``."""
    parser.epilog = _EPILOG
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    what = parser.add_argument_group("what to run (flags override the suite's keys)")
    what.add_argument("--suite", help="a shipped suite's name or a suite TOML file")
    what.add_argument("--name", help="suite name of a sweep given by flags (default: 'cli')")
    what.add_argument("--envs", type=_names, help="environments, comma-separated")
    what.add_argument(
        "--learners",
        type=_names,
        help="learners, comma-separated: a suite's labels (with its options) or registry names",
    )
    what.add_argument("--corruptions", type=_names, help="corruptions, comma-separated")
    what.add_argument(
        "--levels", type=_integers, help="corrupted demonstrations per job: 0,2,4 or 0-4"
    )
    what.add_argument("--n-clean", type=_integers, help="clean demonstrations per job")
    what.add_argument("--seeds", type=_integers, help="seeds: 0,1,2 or 0-9")
    what.add_argument("--eval-episodes", type=int, help="evaluation episodes per job")
    what.add_argument("--env-step-budget", type=int, help="environment steps a learner may take")
    what.add_argument(
        "--control",
        action=argparse.BooleanOptionalAction,
        help="also fit every learner on random-policy rollouts alone (the information-free "
        "control), per env and seed; --no-control drops a suite's controls",
    )
    what.add_argument(
        "--control-rollouts", type=integer(1), help="random rollouts of a control job (default 10)"
    )
    what.add_argument(
        "--opt",
        action="append",
        default=[],
        metavar="LEARNER.KEY=VALUE",
        help="a learner option, by learner label; repeatable",
    )
    what.add_argument(
        "--corruption-opt",
        action="append",
        default=[],
        metavar="CORRUPTION.KEY=VALUE",
        help="a corruption option; repeatable",
    )
    how = parser.add_argument_group("how to run it")
    how.add_argument("--store", type=Path, help="results store (default: results/SUITE.sqlite)")
    how.add_argument("--executor", choices=("local", "ray"), default="local")
    how.add_argument("--workers", type=integer(1), help="worker processes (default: one per core)")
    how.add_argument("--ray-address", help="address of a running Ray cluster (e.g. 'auto')")
    how.add_argument(
        "--job-timeout", type=positive_seconds, metavar="S", help="seconds one job may run"
    )
    how.add_argument(
        "--retry-failed", action="store_true", help="run the jobs stored as failed again"
    )
    how.add_argument(
        "--replace-changed",
        action="store_true",
        help="when a label's options or evaluation settings changed since its rows were "
        "stored, delete its stale rows and run it anew (default: stop and say what changed)",
    )
    how.add_argument(
        "--dry-run",
        action="store_true",
        help="list the jobs still to run and the CPU time they need, and stop",
    )
    how.add_argument(
        "--estimate-from",
        type=Path,
        metavar="STORE",
        help="with --dry-run: measure the CPU time per job on this store's rows "
        "(default: the store the sweep runs into)",
    )
    how.add_argument("--no-progress", action="store_true", help="no progress bar")


def _dotted(pairs: list[str], flag: str) -> dict[str, dict[str, str]]:
    """Split ``["fem.lr=0.1"]`` into ``{"fem": {"lr": "0.1"}}``."""
    grouped: dict[str, dict[str, str]] = defaultdict(dict)
    for key, value in parse_assignments(pairs).items():
        owner, dot, option = key.partition(".")
        if not dot or not owner or not option:
            raise OptionError(f"{flag} '{key}={value}' must look like NAME.KEY=VALUE.")
        grouped[owner][option] = value
    return dict(grouped)


def build_spec(args: argparse.Namespace) -> Any:
    """Return the :class:`~harness.sweep.spec.SweepSpec` the arguments describe."""
    from harness.sweep.spec import SpecError, spec_from_mapping
    from harness.sweep.suites import load_suite

    learner_options = _dotted(args.opt, "--opt")
    corruption_options = _dotted(args.corruption_opt, "--corruption-opt")
    if args.suite:
        spec = load_suite(args.suite)
        if args.name:
            spec = spec.override(name=args.name)
        if args.learners:
            spec = spec.select_learners(args.learners)
    else:
        if not args.envs or not args.learners:
            raise SpecError("Give --suite, or at least --envs and --learners.")
        spec = spec_from_mapping(
            {"name": args.name or "cli", "envs": args.envs, "learners": args.learners},
            source="command line",
        )
    spec = spec.override(
        envs=args.envs if args.suite else None,
        corruptions=args.corruptions,
        n_corrupted=args.levels,
        n_clean=args.n_clean,
        seeds=args.seeds,
        eval_episodes=args.eval_episodes,
        env_step_budget=args.env_step_budget,
        control=args.control,
        control_rollouts=args.control_rollouts,
    )
    if corruption_options:
        merged = {k: dict(v) for k, v in spec.raw.get("corruption_options", {}).items()}
        for name, options in corruption_options.items():
            merged.setdefault(name, {}).update(options)
        spec = spec.override(corruption_options=merged)
    if learner_options:
        spec = spec.with_options(learner_options)
    return spec


def _stored_medians(path: Path) -> dict[tuple[str, str], float]:
    """Median CPU seconds per job of each environment and label in the store at ``path``."""
    from harness.sweep.estimate import median_cpu_seconds
    from harness.sweep.store import ResultsStore

    with ResultsStore.open(path) as existing:
        return median_cpu_seconds(existing.rows(decode=True))


def _print_estimate(
    todo: list[Job], medians: dict[tuple[str, str], float], measured_on: Path
) -> None:
    """Print the CPU time the pending jobs need, by label (:mod:`harness.sweep.estimate`)."""
    from harness.sweep.estimate import estimate_cpu

    estimates = estimate_cpu(todo, medians)
    print(
        f"CPU time left, each job taken at the median CPU time of the ok rows of its "
        f"environment and label in {measured_on}:"
    )
    for e in estimates:
        unmeasured = e.jobs - e.measured_jobs
        if not e.measured_jobs:
            hours = "no such row"
        else:
            hours = f"{e.cpu_seconds / 3600:.1f} CPU-hours"
            hours += f" for {e.measured_jobs}, {unmeasured} with no such row" if unmeasured else ""
        print(f"  {e.label:<16} {e.jobs:>6} jobs  {hours}")
    total = sum(e.cpu_seconds for e in estimates)
    unmeasured = sum(e.jobs - e.measured_jobs for e in estimates)
    note = f", and {unmeasured} jobs with no such row to measure them by" if unmeasured else ""
    print(f"  total: {total / 3600:.1f} CPU-hours{note}.")


def run(args: argparse.Namespace) -> int:
    """Run the sweep; exit 0 if every job succeeded, 1 if some failed, 130 if interrupted.

    Bad input (a suite, an option, a store) goes to :func:`harness.cli.main` (exit 2).
    """
    from rich.console import Console

    from harness.cli.warnings import warn_missing
    from harness.sweep.runner import pending_jobs, print_summary, run_sweep
    from harness.sweep.store import ResultsStore

    console = Console()
    spec = build_spec(args)
    warn_missing(spec.envs)
    store = args.store or Path("results") / f"{spec.name}.sqlite"
    if args.dry_run:
        jobs = spec.jobs()
        statuses: dict[str, str] = {}
        if store.exists():
            with ResultsStore.open(store) as existing:
                statuses = existing.statuses()
        todo = pending_jobs(jobs, statuses, retry_failed=args.retry_failed)
        # Read before listing, so that a bad --estimate-from stops the command at once.
        measured_on = args.estimate_from or (store if store.exists() else None)
        medians = None if measured_on is None else _stored_medians(measured_on)
        for job in todo:
            print(f"{job.key}  {job.describe()}")
        print(f"{len(todo)} of {len(jobs)} jobs to run into {store}.")
        if todo and medians is not None:
            _print_estimate(todo, medians, measured_on)
        return 0
    summary = run_sweep(
        spec,
        store,
        executor=args.executor,
        workers=args.workers,
        ray_address=args.ray_address,
        job_timeout=args.job_timeout,
        retry_failed=args.retry_failed,
        replace_changed=args.replace_changed,
        console=console,
        progress=not args.no_progress,
    )
    print_summary(summary, console)
    return summary.exit_code
