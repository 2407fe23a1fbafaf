"""Running one sweep job: demonstrations, corruption, fit, evaluation, detection, row.

:func:`run_job` is what every executor calls in its worker processes. It never
raises for a failure of the job itself: an exception anywhere (a learner that
raises, an option that does not convert, a budget overrun) becomes a row with
``status = 'failed'`` and the traceback, so one broken job cannot stop a sweep.
"""

from __future__ import annotations

import importlib
import time
import traceback
from typing import Any

from harness.sweep.row import (
    failed_row,
    finite_or_none,
    now,
    plugin_versions,
    spec_columns,
    to_json,
)
from harness.sweep.spec import Job


class BudgetExceededError(RuntimeError):
    """A learner took more environment steps than the job's budget."""


#: Modules every job imports; workers import them before their first job, so
#: that the import time counts neither toward a job's timeout nor its timings.
HEAVY_MODULES = (
    "torch",
    "imitation.data.types",
    "stable_baselines3.common.evaluation",
    "harness.demos",
    "harness.detection",
    "harness.evaluation",
    "harness.plugins",
)


def warm_up() -> None:
    """Import :data:`HEAVY_MODULES`."""
    for module in HEAVY_MODULES:
        importlib.import_module(module)


def run_job(job: Job) -> dict[str, Any]:
    """Run ``job`` and return its row (see :mod:`harness.sweep.row`); never raises.

    The same job gives the same numbers in any process: every random choice
    is derived from ``job.seed``.
    """
    started_at, begin, cpu = now(), time.perf_counter(), time.process_time()
    timings: dict[str, float] = {}
    try:
        row = _execute(job, timings)
    except Exception:
        _timed(timings, "job", begin)
        timings["cpu"] = time.process_time() - cpu
        return failed_row(job, traceback.format_exc(), started_at=started_at, timings=timings)
    _timed(timings, "job", begin)
    # CPU seconds of the worker process: far below "job" means it waited for a core.
    timings["cpu"] = time.process_time() - cpu
    row.update(started_at=started_at, finished_at=now(), timings=to_json(timings))
    return row


def _timed(timings: dict[str, float], stage: str, start: float) -> float:
    end = time.perf_counter()
    timings[stage] = end - start
    return end


def _execute(job: Job, timings: dict[str, float]) -> dict[str, Any]:
    from harness import plugins
    from harness.demos import generate
    from harness.detection import detection_metrics
    from harness.evaluation import evaluate

    clock = time.perf_counter()
    spec = plugins.get_env(job.env)
    clean = generate(spec, job.n_clean, seed=job.seed)
    clock = _timed(timings, "demos", clock)
    demos = clean
    if job.n_corrupted:
        corruption = plugins.make_corruption(job.corruption, dict(job.corruption_options))
        demos = corruption.apply(clean, spec, job.n_corrupted, seed=job.seed)
        clock = _timed(timings, "corruption", clock)
    learner = plugins.make_learner(job.learner, dict(job.learner_options))
    result = learner.fit(demos.trajectories, spec.task(job.env_step_budget), seed=job.seed)
    if result.env_steps > job.env_step_budget:
        raise BudgetExceededError(
            f"Learner '{job.learner}' took {result.env_steps} environment steps; the job's "
            f"env_step_budget is {job.env_step_budget}."
        )
    clock = _timed(timings, "fit", clock)
    evaluation = evaluate(result.policy, spec, episodes=job.eval_episodes, seed=job.eval_seed)
    _timed(timings, "evaluate", clock)
    row = dict(spec_columns(job))
    row.update(plugin_versions(job))
    row.update(
        status="ok",
        mean_return=evaluation.mean,
        normalized_return=finite_or_none(evaluation.normalized),
        episode_returns=to_json(evaluation.returns),
        fit_seconds=result.fit_seconds,
        env_steps=int(result.env_steps),
        weights=None,
        corrupted_labels=to_json(demos.corrupted),
        precision=None,
        recall=None,
        auroc=None,
        diagnostics=to_json(dict(result.diagnostics)),
        traceback=None,
    )
    if result.weights is not None:
        detection = detection_metrics(result.weights, demos.corrupted)
        row.update(
            weights=to_json(result.weights),
            precision=finite_or_none(detection.precision),
            recall=finite_or_none(detection.recall),
            auroc=finite_or_none(detection.auroc),
        )
    return row
