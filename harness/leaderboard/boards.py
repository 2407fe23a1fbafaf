"""The numbers a leaderboard shows, as frozen dataclasses.

:func:`harness.leaderboard.aggregate.aggregate` computes a :class:`Leaderboard`
from result rows; the tables, records, plots and report only read it. A
board is one environment, corruption and number of clean demonstrations;
its :class:`Cell` per learner and :class:`Level` holds the IQM normalized
return over seeds with its interval.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np

    from harness.leaderboard.across import AcrossScore
    from harness.leaderboard.stats import Interval


@dataclass(frozen=True, order=True)
class Level:
    """One corruption level: how many clean and corrupted demonstrations a job had.

    Attributes:
        n_clean: Clean demonstrations.
        n_corrupted: Corrupted demonstrations.

    """

    n_clean: int
    n_corrupted: int

    @property
    def share(self) -> float:
        """``n_corrupted / (n_clean + n_corrupted)``."""
        return self.n_corrupted / (self.n_clean + self.n_corrupted)


@dataclass(frozen=True)
class Cell:
    """One learner at one level of a board.

    Attributes:
        learner: Learner label.
        level: The corruption level.
        n: Successful runs (the N of the IQM and of the raw mean).
        failed: Runs that failed.
        normalized: IQM normalized return over seeds with its 95% interval
            (undefined when the rows carry no normalized return).
        mean_return: Mean over runs of the raw mean episode return.
        seeds: Seeds of the successful runs.

    """

    learner: str
    level: Level
    n: int
    failed: int
    normalized: Interval
    mean_return: float
    seeds: tuple[int, ...]


@dataclass(frozen=True)
class DetectionCell:
    """How well a weighting learner's weights found the corrupted demonstrations at one level.

    Each metric is the mean over the runs where it is defined (precision needs
    a dropped demonstration, recall a corrupted one, AUROC both kinds).

    Attributes:
        learner: Learner label.
        level: The corruption level.
        n: Successful runs that reported weights.
        precision: Mean precision (``nan`` if defined in no run).
        recall: Mean recall.
        auroc: Mean AUROC.

    """

    learner: str
    level: Level
    n: int
    precision: float
    recall: float
    auroc: float


@dataclass(frozen=True)
class Improvement:
    """rliable's probability that the reference learner beats a baseline on a board.

    Attributes:
        learner: Label of the reference learner (X).
        baseline: Label of the other learner (Y).
        probability: ``P(X > Y)`` averaged over the levels both ran, with its interval.
        levels: Number of levels (tasks) averaged over.

    """

    learner: str
    baseline: str
    probability: Interval
    levels: int


def given_away(control: Cell | None) -> float:
    """Return what a task gives a learner without information: its control's IQM.

    A control below the random policy's 0 gives nothing away, so the result
    is at least 0, and 0 without a control (or with an undefined IQM).
    """
    if control is None or math.isnan(control.normalized.value):
        return 0.0
    return max(control.normalized.value, 0.0)


@dataclass(frozen=True)
class Board:
    """Everything measured for one environment, corruption and number of clean demonstrations.

    Attributes:
        env: Environment name.
        corruption: Corruption name.
        corruption_options: The corruption's options.
        n_clean: Clean demonstrations of every job on the board.
        levels: The levels, by increasing share.
        learners: Learner labels, best robustness score first.
        cells: Cells by ``(learner, level)``.
        scores: Robustness score with its interval, by learner.
        detection: Detection cells of the weighting learners, in learner then level order.
        improvements: Probability of improvement of the reference learner over each other.
        controls: The environment's control cell of each learner on the board that has one.
        values: Value from demonstrations by ``(learner, level)``: the cell's IQM minus
            the learner's control IQM, with its interval (only where both are defined).
        value_scores: Robustness score minus the control IQM, by learner (where both exist).
        curves: What each learner's robustness score was computed from: its measured
            shares ``(L,)`` and the normalized returns of its runs at each.
        control_returns: Normalized returns of each learner's control runs on the
            board's environment (learners with controls only).

    """

    env: str
    corruption: str
    corruption_options: Mapping[str, Any]
    n_clean: int
    levels: tuple[Level, ...]
    learners: tuple[str, ...]
    cells: Mapping[tuple[str, Level], Cell]
    scores: Mapping[str, Interval]
    detection: tuple[DetectionCell, ...]
    improvements: tuple[Improvement, ...]
    controls: Mapping[str, Cell]
    values: Mapping[tuple[str, Level], Interval]
    value_scores: Mapping[str, Interval]
    curves: Mapping[str, tuple[tuple[float, ...], tuple[np.ndarray, ...]]]
    control_returns: Mapping[str, np.ndarray]

    def given_away(self, label: str) -> float:
        """What the task gives ``label`` on this board without information (:func:`given_away`)."""
        return given_away(self.controls.get(label))

    @property
    def best(self) -> str | None:
        """The learner whose robustness score most exceeds what the task gives away to it.

        Without controls this is the highest robustness score. With them, the
        score counts above :meth:`given_away`, so a learner that scores as well
        fitted on random rollouts alone is not the best of a board for it. Ties
        go to the higher score; ``None`` if no score is defined.
        """
        defined = [lb for lb in self.learners if not math.isnan(self.scores[lb].value)]
        return max(
            defined, key=lambda lb: self.scores[lb].value - self.given_away(lb), default=None
        )


@dataclass(frozen=True)
class Control:
    """A learner's information-free control on one environment: fitted on random rollouts alone.

    Attributes:
        env: Environment name.
        cell: Its cell (level: 0 clean plus the random rollouts): IQM normalized
            return over seeds with its 95% interval, N and raw return.

    """

    env: str
    cell: Cell


@dataclass(frozen=True)
class Cost:
    """What one learner cost on one environment, over all its successful runs.

    Attributes:
        env: Environment name.
        learner: Learner label.
        runs: Successful runs.
        fit_seconds_mean: Mean fit wall time.
        fit_seconds_max: Longest fit.
        cpu_seconds_mean: Mean CPU time of a whole job (``nan`` if not recorded).
        env_steps_mean: Mean environment steps used while fitting.
        env_steps_max: Most environment steps one fit used.
        env_step_budget: The budget the runs were given (``None`` if not recorded).

    """

    env: str
    learner: str
    runs: int
    fit_seconds_mean: float
    fit_seconds_max: float
    cpu_seconds_mean: float
    env_steps_mean: float
    env_steps_max: int
    env_step_budget: int | None


@dataclass(frozen=True)
class LearnerInfo:
    """Where a learner label comes from.

    Attributes:
        label: Learner label.
        learner: Registry name.
        options: Options given in the suite.
        distribution: Distribution that provides it.
        versions: That distribution's versions in the label's rows, sorted (several
            when some rows were rerun with a newer version and others stand).

    """

    label: str
    learner: str
    options: Mapping[str, Any]
    distribution: str
    versions: tuple[str, ...]


@dataclass(frozen=True)
class Reference:
    """The returns that map to normalized 0 and 1 in an environment's rows.

    Recovered from the rows themselves (a least-squares line through their raw
    and normalized returns), so they are the references the runs were scored
    with, whatever the installed package says today.

    Attributes:
        env: Environment name.
        random: Return of the uniform random policy (normalized 0).
        expert: Return of the expert (normalized 1).

    """

    env: str
    random: float
    expert: float


@dataclass(frozen=True)
class Leaderboard:
    """The aggregated numbers of one suite's rows.

    Attributes:
        suite: Suite name.
        boards: Boards by environment, corruption and number of clean demonstrations.
        across: Each learner's robustness averaged over the environments of a
            corruption, and over every board (:mod:`harness.leaderboard.across`).
        controls: The controls by environment and learner (empty without control rows).
        costs: Costs by environment and learner (control jobs included).
        learners: The learner labels, sorted.
        references: Normalization references by environment.
        versions: Versions recorded in the rows, by package (several if runs differed).
        harness_versions: Harness versions that ran the jobs.
        seeds: Seeds of the successful runs.
        eval_episodes: Evaluation episodes per job (distinct values).
        runs: Rows read.
        failed: Rows whose job failed.

    """

    suite: str
    boards: tuple[Board, ...]
    across: tuple[AcrossScore, ...]
    controls: tuple[Control, ...]
    costs: tuple[Cost, ...]
    learners: tuple[LearnerInfo, ...]
    references: tuple[Reference, ...]
    versions: Mapping[str, tuple[str, ...]]
    harness_versions: tuple[str, ...]
    seeds: tuple[int, ...]
    eval_episodes: tuple[int, ...]
    runs: int
    failed: int
