"""One trial: fit a learner to a dataset, score its weights, evaluate its policy.

``harness fit`` (one dataset from disk, a report) and every sweep job (a
dataset made from the job's seed, a stored row) run the same
:func:`run_trial`, so the two can never differ in what they check or measure.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from harness.dataset import Demonstrations
from harness.detection import Detection, detection_metrics
from harness.evaluation import Evaluation, evaluate
from harness.learner import FitResult, Learner

if TYPE_CHECKING:
    from harness.envs.spec import EnvSpec


class BudgetExceededError(RuntimeError):
    """A learner took more environment steps than its budget."""


@dataclass(frozen=True)
class TrialResult:
    """What one trial measured.

    Attributes:
        fit: The learner's result (policy, weights, diagnostics, fit time).
        detection: The weights scored against the dataset's ground truth, or
            ``None`` for a learner that reports no weights.
        evaluation: The policy's returns, or ``None`` when evaluation was skipped.
        evaluate_seconds: Wall time of the evaluation (0 when skipped).

    """

    fit: FitResult
    detection: Detection | None
    evaluation: Evaluation | None
    evaluate_seconds: float = 0.0

    def outcome(self) -> dict[str, Any]:
        """Return the measured numbers as plain Python values (lists, floats, ``None``).

        The keys are the result columns shared by a sweep row and a ``harness
        fit`` report; non-finite numbers become ``None``.
        """
        weights, detection, evaluation = self.fit.weights, self.detection, self.evaluation
        return {
            "weights": None if weights is None else np.asarray(weights).tolist(),
            "precision": None if detection is None else finite_or_none(detection.precision),
            "recall": None if detection is None else finite_or_none(detection.recall),
            "auroc": None if detection is None else finite_or_none(detection.auroc),
            "fit_seconds": self.fit.fit_seconds,
            "env_steps": int(self.fit.env_steps),
            "mean_return": None if evaluation is None else evaluation.mean,
            "normalized_return": None
            if evaluation is None
            else finite_or_none(evaluation.normalized),
            "episode_returns": None if evaluation is None else evaluation.returns.tolist(),
        }


def finite_or_none(value: float | None) -> float | None:
    """Return ``value`` as a float, or ``None`` for ``None``, NaN and infinities.

    Stored rows and JSON reports hold no non-finite numbers: SQLite has no NaN
    and JSON has neither.
    """
    if value is None or not math.isfinite(value):
        return None
    return float(value)


def run_trial(
    spec: EnvSpec,
    learner: Learner,
    demos: Demonstrations,
    *,
    seed: int,
    env_step_budget: int,
    eval_episodes: int,
    eval_seed: int,
    name: str | None = None,
) -> TrialResult:
    """Fit ``learner`` to ``demos`` of ``spec``, score its weights and evaluate it.

    Args:
        spec: The environment the demonstrations come from.
        learner: The learner, built with its options.
        demos: The dataset; the learner sees its trajectories, never its labels.
        seed: Seed of the fit.
        env_step_budget: Most environment steps the learner may take.
        eval_episodes: Greedy evaluation episodes; 0 skips the evaluation.
        eval_seed: Seed of the evaluation episodes.
        name: The learner's registry name, for error messages (default: its class name).

    Raises:
        BudgetExceededError: The learner took more environment steps than allowed.

    """
    result = learner.fit(list(demos.trajectories), spec.task(env_step_budget), seed=seed)
    if result.env_steps > env_step_budget:
        raise BudgetExceededError(
            f"Learner '{name or type(learner).__name__}' took {result.env_steps} environment "
            f"steps; its env_step_budget is {env_step_budget}."
        )
    detection = None
    if result.weights is not None:
        detection = detection_metrics(result.weights, demos.corrupted)
    evaluation, seconds = None, 0.0
    if eval_episodes > 0:
        start = time.perf_counter()
        evaluation = evaluate(result.policy, spec, episodes=eval_episodes, seed=eval_seed)
        seconds = time.perf_counter() - start
    return TrialResult(result, detection, evaluation, seconds)
