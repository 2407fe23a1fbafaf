"""From result rows to every number a leaderboard shows.

Rows are grouped into *boards*, one per environment, corruption and number of
clean demonstrations. A board's columns are its corruption levels (the share
of corrupted demonstrations); the jobs without corrupted demonstrations (run
once per environment under the corruption ``"none"``) are the zero level of
every board of their environment. In a board, each learner configuration
(row ``label``) gets per level a :class:`Cell` (IQM normalized return over
seeds with its 95% stratified-bootstrap interval), a robustness score over
the levels, detection metrics if it weights demonstrations, and, for the
reference learner (a suite key, or ``--reference``), its probability of
improvement over each other learner.

Rows of information-free controls (:func:`harness.sweep.jobs.is_control`: a
learner fitted on random rollouts alone) are on no board of their own. Each
learner's control on an environment is a :class:`Control`, and every board of
that environment also shows, per cell, the *value from demonstrations*: the
cell's IQM minus the learner's control IQM, and likewise the robustness score
minus it. Rows without controls give boards without these numbers.

Every bootstrap is seeded from the names of what it measures (environment,
corruption, learner, level), so the same rows give the same numbers, and
adding a learner to a suite leaves the other learners' intervals unchanged.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from harness.leaderboard import stats
from harness.leaderboard.across import across_environments
from harness.leaderboard.boards import (
    Board,
    Cell,
    Control,
    Cost,
    DetectionCell,
    Improvement,
    Leaderboard,
    LearnerInfo,
    Level,
    Reference,
)
from harness.leaderboard.rows import Run
from harness.leaderboard.stats import NAN_INTERVAL, Interval, bootstrap_seed
from harness.sweep.jobs import NO_CORRUPTION


def _mean(values: Iterable[float]) -> float:
    finite = [v for v in values if not math.isnan(v)]
    return float(np.mean(finite)) if finite else float("nan")


def _normalized(runs: Sequence[Run]) -> np.ndarray:
    return np.array(
        [r.normalized_return for r in runs if r.ok and not math.isnan(r.normalized_return)]
    )


def _cell(board_key: tuple, label: str, level: Level, runs: Sequence[Run], reps: int) -> Cell:
    values = _normalized(runs)
    ok = [r for r in runs if r.ok]
    normalized = NAN_INTERVAL
    if len(values):
        seed = bootstrap_seed(*board_key, label, level.n_clean, level.n_corrupted)
        normalized = stats.iqm_interval(values, seed=seed, reps=reps)
    return Cell(
        learner=label,
        level=level,
        n=len(ok),
        failed=len(runs) - len(ok),
        normalized=normalized,
        mean_return=_mean(r.mean_return for r in ok),
        seeds=tuple(sorted(r.seed for r in ok)),
    )


def _detection(label: str, level: Level, runs: Sequence[Run]) -> DetectionCell:
    weighted = [r for r in runs if r.ok and r.weighted]
    return DetectionCell(
        learner=label,
        level=level,
        n=len(weighted),
        precision=_mean(r.precision for r in weighted),
        recall=_mean(r.recall for r in weighted),
        auroc=_mean(r.auroc for r in weighted),
    )


def _rank(scores: Mapping[str, Interval]) -> tuple[str, ...]:
    def key(label: str) -> tuple[bool, float, str]:
        value = scores[label].value
        return (math.isnan(value), -value if not math.isnan(value) else 0.0, label)

    return tuple(sorted(scores, key=key))


def _board(
    env: str,
    corruption: str,
    n_clean: int,
    runs: Sequence[Run],
    *,
    controls: Mapping[str, tuple[Cell, np.ndarray]],
    reference_learner: str,
    reps: int,
) -> Board:
    key = (env, corruption, n_clean)
    levels = tuple(sorted({Level(r.n_clean, r.n_corrupted) for r in runs}, key=lambda v: v.share))
    by_cell: dict[tuple[str, Level], list[Run]] = {}
    for run in runs:
        by_cell.setdefault((run.label, Level(run.n_clean, run.n_corrupted)), []).append(run)
    labels = sorted({label for label, _ in by_cell})
    cells = {k: _cell(key, k[0], k[1], v, reps) for k, v in sorted(by_cell.items())}
    scores: dict[str, Interval] = {}
    value_scores: dict[str, Interval] = {}
    curves: dict[str, tuple[tuple[float, ...], tuple[np.ndarray, ...]]] = {}
    for label in labels:
        curve = [cells[(label, lv)] for lv in levels if (label, lv) in cells]
        curve = [cell for cell in curve if not math.isnan(cell.normalized.value)]
        strata = [_normalized(by_cell[(label, c.level)]) for c in curve]
        shares = [c.level.share for c in curve]
        if curve:
            curves[label] = (tuple(shares), tuple(strata))
        scores[label] = (
            stats.robustness_score(
                shares, strata, seed=bootstrap_seed(*key, label, "robustness"), reps=reps
            )
            if curve
            else NAN_INTERVAL
        )
        control = controls.get(label)
        if control is not None and len(control[1]) and not math.isnan(scores[label].value):
            value_scores[label] = stats.robustness_gain(
                shares, strata, control[1], seed=bootstrap_seed(*key, label, "value"), reps=reps
            )
    values = {
        (label, level): stats.iqm_difference(
            _normalized(by_cell[(label, level)]),
            controls[label][1],
            seed=bootstrap_seed(*key, label, level.n_clean, level.n_corrupted, "value"),
            reps=reps,
        )
        for (label, level), cell in cells.items()
        if label in controls and len(controls[label][1]) and not math.isnan(cell.normalized.value)
    }
    weighting = [label for label in labels if any(r.weighted for r in runs if r.label == label)]
    detection = tuple(
        _detection(label, lv, by_cell[(label, lv)])
        for label in weighting
        for lv in levels
        if (label, lv) in by_cell
    )
    learner_of = {run.label: run.learner for run in runs}
    improvements = []
    for x in (lb for lb in labels if learner_of[lb] == reference_learner):
        for y in (lb for lb in labels if learner_of[lb] != reference_learner):
            shared = [lv for lv in levels if cells.get((x, lv)) and cells.get((y, lv))]
            shared = [
                lv
                for lv in shared
                if not math.isnan(cells[(x, lv)].normalized.value)
                and not math.isnan(cells[(y, lv)].normalized.value)
            ]
            if not shared:
                continue
            probability = stats.probability_of_improvement(
                [_normalized(by_cell[(x, lv)]) for lv in shared],
                [_normalized(by_cell[(y, lv)]) for lv in shared],
                seed=bootstrap_seed(*key, x, y, "improvement"),
                reps=reps,
            )
            improvements.append(Improvement(x, y, probability, len(shared)))
    options = next((r.corruption_options for r in runs if r.corruption == corruption), {})
    return Board(
        env=env,
        corruption=corruption,
        corruption_options=options,
        n_clean=n_clean,
        levels=levels,
        learners=_rank(scores),
        cells=cells,
        scores=scores,
        detection=detection,
        improvements=tuple(improvements),
        controls={label: controls[label][0] for label in labels if label in controls},
        values=values,
        value_scores=value_scores,
        curves=curves,
        control_returns={
            label: controls[label][1]
            for label in labels
            if label in controls and len(controls[label][1])
        },
    )


def _controls(runs: Sequence[Run], reps: int) -> dict[tuple[str, str], tuple[Cell, np.ndarray]]:
    """Each learner's control cell and normalized returns, by ``(env, label)``."""
    groups: dict[tuple[str, str], list[Run]] = {}
    for run in runs:
        groups.setdefault((run.env, run.label), []).append(run)
    controls = {}
    for (env, label), group in sorted(groups.items()):
        # _one_setting has checked that all controls of a label have one level.
        level = Level(0, group[0].n_corrupted)
        cell = _cell((env, "control"), label, level, group, reps)
        controls[(env, label)] = (cell, _normalized(group))
    return controls


def _costs(runs: Sequence[Run]) -> tuple[Cost, ...]:
    groups: dict[tuple[str, str], list[Run]] = {}
    for run in runs:
        groups.setdefault((run.env, run.label), []).append(run)
    costs = []
    for (env, label), group in sorted(groups.items()):
        ok = [r for r in group if r.ok]
        budgets = [r.env_step_budget for r in group if r.env_step_budget is not None]
        costs.append(
            Cost(
                env=env,
                learner=label,
                runs=len(ok),
                fit_seconds_mean=_mean(r.fit_seconds for r in ok),
                fit_seconds_max=max((r.fit_seconds for r in ok), default=float("nan")),
                cpu_seconds_mean=_mean(r.cpu_seconds for r in ok),
                env_steps_mean=_mean(float(r.env_steps) for r in ok),
                env_steps_max=max((r.env_steps for r in ok), default=0),
                env_step_budget=max(budgets) if budgets else None,
            )
        )
    return tuple(costs)


def _reference(env: str, runs: Sequence[Run]) -> Reference | None:
    pairs = sorted(
        {
            (r.normalized_return, r.mean_return)
            for r in runs
            if r.ok and not math.isnan(r.normalized_return) and not math.isnan(r.mean_return)
        }
    )
    if len({n for n, _ in pairs}) < 2:
        return None
    normalized, raw = np.array(pairs).T
    slope, intercept = np.polyfit(normalized, raw, 1)
    return Reference(env, float(intercept), float(intercept + slope))


def _learners(runs: Sequence[Run]) -> tuple[LearnerInfo, ...]:
    first: dict[str, Run] = {}
    versions: dict[str, set[str]] = {}
    for run in runs:
        first.setdefault(run.label, run)
        if run.learner_version:
            versions.setdefault(run.label, set()).add(run.learner_version)
    return tuple(
        LearnerInfo(
            label,
            run.learner,
            run.learner_options,
            run.learner_distribution,
            tuple(sorted(versions.get(label, ()))),
        )
        for label, run in sorted(first.items())
    )


def _versions(runs: Sequence[Run]) -> dict[str, tuple[str, ...]]:
    seen: dict[str, set[str]] = {}
    for run in runs:
        for package, version in run.versions.items():
            if version is not None:
                seen.setdefault(package, set()).add(str(version))
    return {package: tuple(sorted(v)) for package, v in sorted(seen.items())}


def options_text(options: Mapping[str, Any]) -> str:
    """Options as compact, key-sorted JSON (``{}`` when there are none)."""
    return json.dumps(dict(options), sort_keys=True, separators=(",", ":"))


class MixedSettingsError(ValueError):
    """Rows under one label (or one corruption) that were run with different settings."""


def _one_setting(runs: Sequence[Run]) -> None:
    """Refuse to pool rows of one label, or one corruption, that ran with different settings.

    A rerun after changing a learner option or the evaluation episodes leaves
    the old rows beside the new ones; pooled, they would make one cell of two
    experiments while the setup table shows only one of them.
    """
    groups: dict[tuple[str, ...], dict[str, set[str]]] = {}
    for run in runs:
        label = groups.setdefault(("label", run.env, run.label), {})
        label.setdefault("learner", set()).add(run.learner)
        label.setdefault("learner_options", set()).add(options_text(run.learner_options))
        # Unknown (0 or None: an older row format, or a failed job's row) is no conflict.
        if run.episodes:
            label.setdefault("eval_episodes", set()).add(str(run.episodes))
        if run.env_step_budget is not None:
            label.setdefault("env_step_budget", set()).add(str(run.env_step_budget))
        if run.is_control:
            label.setdefault("control_rollouts", set()).add(str(run.n_corrupted))
        if run.corruption != NO_CORRUPTION:
            corruption = groups.setdefault(("corruption", run.env, run.corruption), {})
            corruption.setdefault("corruption_options", set()).add(
                options_text(run.corruption_options)
            )
    for (kind, env, name), settings in sorted(groups.items()):
        differing = {k: v for k, v in settings.items() if len(v) > 1}
        if differing:
            details = "; ".join(f"{k} {' vs '.join(sorted(v))}" for k, v in differing.items())
            raise MixedSettingsError(
                f"The rows of {kind} '{name}' on {env} were run with different settings "
                f"({details}); pooling them would mix two experiments. Keep the rows of one "
                "setting (harness run --replace-changed deletes the stale ones from a store)."
            )


def aggregate(
    runs: Sequence[Run],
    *,
    reference_learner: str,
    reps: int = stats.DEFAULT_REPS,
) -> Leaderboard:
    """Compute every leaderboard number of one suite's runs.

    Args:
        runs: The parsed rows (see :mod:`harness.leaderboard.rows`), all of one suite.
        reference_learner: Registry name of the learner compared with every other one
            (every label of that learner is compared with every label of the others).
        reps: Bootstrap resamples per interval.

    Raises:
        ValueError: No rows, or rows of more than one suite.
        MixedSettingsError: Rows of one label or corruption ran with different settings.

    """
    if not runs:
        raise ValueError("No result rows to make a leaderboard from.")
    suites = sorted({r.suite for r in runs})
    if len(suites) > 1:
        raise ValueError(
            f"The rows belong to several suites ({', '.join(suites)}); "
            f"make one leaderboard per suite (--suite NAME)."
        )
    runs = sorted(runs, key=lambda r: r.job_key)
    _one_setting(runs)
    controls = _controls([r for r in runs if r.is_control], reps)
    boards = []
    for env in sorted({r.env for r in runs}):
        env_runs = [r for r in runs if r.env == env and not r.is_control]
        env_controls = {label: c for (e, label), c in controls.items() if e == env}
        corruptions = sorted({r.corruption for r in env_runs} - {NO_CORRUPTION})
        for corruption in corruptions or [NO_CORRUPTION]:
            for n_clean in sorted({r.n_clean for r in env_runs if r.corruption == corruption}):
                members = [
                    r
                    for r in env_runs
                    if r.n_clean == n_clean
                    and (
                        r.corruption == corruption
                        or (r.corruption == NO_CORRUPTION and r.n_corrupted == 0)
                    )
                ]
                boards.append(
                    _board(
                        env,
                        corruption,
                        n_clean,
                        members,
                        controls=env_controls,
                        reference_learner=reference_learner,
                        reps=reps,
                    )
                )
    references = tuple(
        ref
        for env in sorted({r.env for r in runs})
        if (ref := _reference(env, [r for r in runs if r.env == env])) is not None
    )
    return Leaderboard(
        suite=suites[0],
        boards=tuple(boards),
        across=across_environments(boards, reps=reps),
        controls=tuple(Control(env, cell) for (env, _), (cell, _) in controls.items()),
        costs=_costs(runs),
        learners=_learners(runs),
        references=references,
        versions=_versions(runs),
        harness_versions=tuple(sorted({r.harness_version for r in runs if r.harness_version})),
        seeds=tuple(sorted({r.seed for r in runs if r.ok})),
        eval_episodes=tuple(sorted({r.episodes for r in runs if r.ok and r.episodes})),
        runs=len(runs),
        failed=sum(not r.ok for r in runs),
    )
