"""What a sweep worker does with one job: make its dataset, run its trial, return its row.

:func:`run_job` is what every executor calls in its worker processes: it makes
the job's demonstrations (and corruption) from the job's seed, runs
:func:`harness.trial.run_trial` and turns the result into a row. It never
raises for a failure of the job itself: an exception anywhere (a learner that
raises, an option that does not convert, a budget overrun) becomes a row with
``status = 'failed'`` and the traceback, so one broken job cannot stop a sweep.
"""

from __future__ import annotations

import copy
import ctypes
import functools
import importlib
import json
import time
import traceback
from collections import OrderedDict
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from harness.dataset import Demonstrations
from harness.sweep.jobs import Job
from harness.sweep.row import failed_row, now, plugin_versions, spec_columns, to_json

if TYPE_CHECKING:
    from harness.envs.spec import EnvSpec

#: Modules every job imports; workers import them before their first job, so
#: that the import time counts neither toward a job's timeout nor its timings.
HEAVY_MODULES = (
    "torch",
    "imitation.data.types",
    "stable_baselines3.common.evaluation",
    "harness.demos",
    "harness.plugins",
    "harness.trial",
)


#: Datasets a worker keeps from its last jobs. Jobs come cell by cell (every
#: learner of a cell in a row) and every level of a seed starts from the same
#: clean demonstrations, so most jobs of a sweep find theirs here; a few
#: datasets of 20 LunarLander episodes are a few MB.
CACHED_DATASETS = 8
_datasets: OrderedDict[tuple, Demonstrations] = OrderedDict()


def _cached(key: tuple, make: Callable[[], Demonstrations]) -> Demonstrations:
    """Return a private copy of the dataset made by ``make``, made once per ``key``.

    Datasets are deterministic in their key, so a cached one is the one the
    job would make; the copy keeps a learner that writes into its arrays from
    changing the next job's data.
    """
    if key in _datasets:
        _datasets.move_to_end(key)
    else:
        _datasets[key] = make()
        if len(_datasets) > CACHED_DATASETS:
            _datasets.popitem(last=False)
    return copy.deepcopy(_datasets[key])


#: glibc ``mallopt`` settings of a worker process: keep up to 64 MB of freed
#: heap (``M_TRIM_THRESHOLD``, -1), grow it 16 MB at a time (``M_TOP_PAD``, -2)
#: and serve allocations below 32 MB from it (``M_MMAP_THRESHOLD``, -3). With
#: glibc's defaults TRPO's batch tensors give their pages back to the kernel
#: after every update and fault them in again: a FEM job on fixed-horizon
#: MountainCar took 1.7 M page faults and 7 s of system time, 39 k and 0.4 s
#: with these, 6% less CPU time in all (3% on Hopper; BCND unchanged;
#: ``benchmarks/results/worker-allocator/``). Only where memory comes from
#: changes, not what is computed: the rows are identical.
MALLOC_SETTINGS = ((-1, 64 << 20), (-2, 16 << 20), (-3, 32 << 20))


@functools.cache
def keep_freed_memory() -> None:
    """Apply :data:`MALLOC_SETTINGS` to this process once; a no-op where the C library is not glibc.

    :func:`run_job` calls it, so every executor's workers get it without a
    start-up hook of their own; the settings are the process's, so once is enough.
    """
    try:
        mallopt = ctypes.CDLL(None).mallopt  # the C library this Python runs on
    except (OSError, AttributeError, TypeError):
        return  # macOS, musl, Windows: their allocators keep their own defaults
    for parameter, value in MALLOC_SETTINGS:
        mallopt(parameter, value)


def warm_up() -> None:
    """Import :data:`HEAVY_MODULES`."""
    for module in HEAVY_MODULES:
        importlib.import_module(module)


def run_job(job: Job) -> dict[str, Any]:
    """Run ``job`` and return its row (see :mod:`harness.sweep.row`); never raises.

    The same job gives the same numbers in any process: every random choice
    is derived from ``job.seed``.
    """
    keep_freed_memory()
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
    from harness.trial import run_trial

    clock = time.perf_counter()
    spec = plugins.get_env(job.env)
    clean_key = (job.env, job.n_clean, job.seed)
    if job.n_clean:
        demos = _cached(clean_key, lambda: generate(spec, job.n_clean, seed=job.seed))
    else:
        # A control job: the corruption's rollouts will be all its demonstrations.
        demos = _no_demonstrations(spec, job.seed)
    clock = _timed(timings, "demos", clock)
    if job.n_corrupted:
        corruption = plugins.make_corruption(job.corruption, dict(job.corruption_options))
        key = (
            *clean_key,
            job.corruption,
            json.dumps(dict(job.corruption_options), sort_keys=True, default=repr),
            job.n_corrupted,
        )
        clean = demos
        demos = _cached(key, lambda: corruption.apply(clean, spec, job.n_corrupted, seed=job.seed))
        clock = _timed(timings, "corruption", clock)
    learner = plugins.make_learner(job.learner, dict(job.learner_options))
    trial = run_trial(
        spec,
        learner,
        demos,
        seed=job.seed,
        env_step_budget=job.env_step_budget,
        eval_episodes=job.eval_episodes,
        eval_seed=job.eval_seed,
        name=job.learner,
    )
    timings["evaluate"] = trial.evaluate_seconds
    timings["fit"] = time.perf_counter() - clock - trial.evaluate_seconds
    outcome = trial.outcome()
    row = dict(spec_columns(job))
    row.update(plugin_versions(job))
    row.update(outcome)
    row.update(
        status="ok",
        episode_returns=to_json(outcome["episode_returns"]),
        weights=None if outcome["weights"] is None else to_json(outcome["weights"]),
        corrupted_labels=to_json(demos.corrupted),
        diagnostics=to_json(dict(trial.fit.diagnostics)),
        traceback=None,
    )
    return row


def _no_demonstrations(spec: EnvSpec, seed: int) -> Demonstrations:
    """Return an empty dataset of ``spec`` that a corruption can add rollouts to.

    A multi-agent dataset carries its team layout (here of zero joint
    episodes), which the joint corruption extends.
    """
    from harness.multiagent.sharing import TEAM_KEY, TeamLayout
    from harness.multiagent.spec import MultiAgentEnvSpec

    info = {}
    if isinstance(spec, MultiAgentEnvSpec):
        info[TEAM_KEY] = TeamLayout.regular(spec.agents, 0).to_info()
    return Demonstrations((), np.zeros(0, dtype=bool), spec.name, seed, info=info)
