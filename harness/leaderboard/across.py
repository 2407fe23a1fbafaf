"""Scores across environments: each learner's robustness averaged over a corruption's boards.

A board's robustness score says how one learner holds up against one
corruption in one environment. Which learner is most robust against a
corruption *in general* is the mean of its scores over the environments that
corruption was run in, and the mean over every board answers it for all
corruptions at once (:data:`ALL`). Each environment weighs the same; the
interval resamples the seeds within every environment and level
(:func:`harness.leaderboard.stats.mean_robustness_score`).

A learner is scored only where it has a robustness score on every board of
the group: a mean over fewer environments than the others' would not be
comparable with theirs. Groups of a single board are left out, their numbers
being the board's own. Where the rows have information-free controls, each
mean also comes as a *value from demonstrations*: the mean over the boards of
the score minus the learner's control on the board's environment.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from harness.leaderboard import stats
from harness.leaderboard.boards import given_away
from harness.leaderboard.stats import NAN_INTERVAL, Interval

if TYPE_CHECKING:
    from harness.leaderboard.boards import Board, Cell

#: The group of every board, whatever its corruption.
ALL = "all"


@dataclass(frozen=True)
class AcrossScore:
    """One learner's mean robustness score over the boards of one corruption (or :data:`ALL`).

    Attributes:
        corruption: Corruption name, or :data:`ALL`.
        n_clean: Clean demonstrations of the boards' jobs.
        learner: Learner label.
        score: Mean robustness score with its 95% interval (``nan`` where the
            learner lacks a score on some board of the group).
        value: Value from demonstrations: the mean over the boards of the score
            minus the learner's control IQM on the board's environment, with its
            interval (``nan`` unless the learner has a score and a control on
            every board of the group).
        boards: Boards of the group (environments, for one corruption).
        envs: The boards' environments, sorted.

    """

    corruption: str
    n_clean: int
    learner: str
    score: Interval
    value: Interval
    boards: int
    envs: tuple[str, ...]


def across_environments(
    boards: Sequence[Board], *, reps: int = stats.DEFAULT_REPS
) -> tuple[AcrossScore, ...]:
    """Return every learner's mean robustness score per corruption, then over all boards.

    A corruption's group is its boards of one number of clean demonstrations,
    kept when it spans two environments or more; :data:`ALL` groups every
    board of that number, kept when it spans two corruptions or more.

    Args:
        boards: The leaderboard's boards.
        reps: Bootstrap resamples per interval.

    Returns:
        Scores by group (corruptions sorted, :data:`ALL` last), then learner label.

    """
    scored = [b for b in boards if b.curves]
    groups: dict[tuple[str, int], list[Board]] = {}
    for board in scored:
        groups.setdefault((board.corruption, board.n_clean), []).append(board)
    groups = {key: members for key, members in groups.items() if len(members) > 1}
    for n_clean in sorted({b.n_clean for b in scored}):
        members = [b for b in scored if b.n_clean == n_clean]
        if len({b.corruption for b in members}) > 1:
            groups[(ALL, n_clean)] = members
    results = []
    for corruption, n_clean in sorted(groups, key=lambda k: (k[0] == ALL, k[0], k[1])):
        members = groups[(corruption, n_clean)]
        envs = tuple(sorted({b.env for b in members}))
        for label in sorted({label for b in members for label in b.curves}):
            score = value = NAN_INTERVAL
            if all(label in b.curves for b in members):
                curves = [b.curves[label] for b in members]
                seed = stats.bootstrap_seed("across", corruption, n_clean, label)
                score = stats.mean_robustness_score(curves, seed=seed, reps=reps)
                if all(label in b.control_returns for b in members):
                    value = stats.mean_robustness_gain(
                        curves,
                        [b.control_returns[label] for b in members],
                        seed=stats.bootstrap_seed("across", corruption, n_clean, label, "value"),
                        reps=reps,
                    )
            results.append(
                AcrossScore(corruption, n_clean, label, score, value, len(members), envs)
            )
    return tuple(results)


def best_learner(
    scores: Sequence[AcrossScore], controls: Mapping[tuple[str, str], Cell]
) -> str | None:
    """Return the learner of one group whose mean score most exceeds what its tasks give away.

    As a board's :attr:`~harness.leaderboard.boards.Board.best`: each mean
    counts above the mean over the group's environments of what each gives
    the learner without information (:func:`~harness.leaderboard.boards.given_away`),
    so without controls this is the highest mean. Ties go to the higher mean,
    then the label.

    Args:
        scores: One group's scores, one per learner.
        controls: Control cells by environment and learner label.

    Returns:
        The learner label, ``None`` if no mean is defined.

    """

    def rank(score: AcrossScore) -> tuple[float, float, str]:
        away = [given_away(controls.get((env, score.learner))) for env in score.envs]
        return (sum(away) / len(away) - score.score.value, -score.score.value, score.learner)

    defined = [s for s in scores if not math.isnan(s.score.value)]
    return min(defined, key=rank).learner if defined else None
