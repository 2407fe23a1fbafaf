"""Choosing RM-ENT's state feature map from the data, by held-out likelihood.

No single feature map suits every task: a plain logistic regression on the
standardized observation (:class:`harness.features.LinearFeatures`, R-PIL's
model) imitates LunarLander's and CartPole's experts where 200 random
Fourier features overfit ten demonstrations, while one-hot cells are the
only sensible map of a grid's cell index. So the candidates are the linear
map (for vector observations only: a categorical index has no linear
meaning; for a categorical one the task's map with a constant feature,
:class:`harness.features.WithBias`, which predicts a cell no other
demonstration visited by what they do elsewhere) and the task's default,
and the one whose policy predicts held-out
trusted demonstrations best (:func:`rment_plugin.crossfit.heldout`, whole
demonstrations held out) is used. The held-out likelihood measures what
imitation needs, predicting the expert's actions in states the fit has not
seen, and it penalizes a map that memorizes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np

from harness.features import FeatureMap, LinearFeatures, WithBias
from harness.task import Task
from rment_plugin.crossfit import FitSettings, heldout_log_likelihood
from rment_plugin.data import StackedDemos, stack_observations
from rment_plugin.model import MAX_ENT, PolicyModel

if TYPE_CHECKING:
    from imitation.data.types import Trajectory

#: The values of RM-ENT's ``feature_choice`` option.
CHOICES = ("auto", "linear", "task")
#: Folds and loose L-BFGS settings of the comparison: the candidates differ by
#: tenths of a nat per step, far more than a loose fit's error.
CHOICE_FOLDS = 2
CHOICE_TOL = 1e-5
CHOICE_MAX_ITER = 200
#: How ``Box`` candidates are compared: the median over the trusted
#: demonstrations of each one's held-out average log-likelihood. A Gaussian's
#: density has no floor, so under the total per transition one held-out
#: demonstration in states the others never reached can outweigh the rest: on
#: the development seeds 100-119 that total took the linear map on 9 of 20
#: Hopper seeds (its policy returned 0.15 normalized there on average, the
#: Fourier map's 1.02); the median took the closed-loop better map on every
#: Hopper, Pendulum and InvertedPendulum seed and the linear map on every
#: LunarLanderContinuous seed (benchmarks/results/rment-dev-choices/README.md).
BOX_STATISTIC = "demo-median"


def candidates(task: Task, choice: str) -> dict[str, FeatureMap]:
    """Return the candidate maps (unfitted) of ``choice`` for ``task``, by name.

    Raises:
        ValueError: ``choice`` is not one of :data:`CHOICES`, or it names a map
            the task does not have.

    """
    if choice not in CHOICES:
        raise ValueError(
            f"RM-ENT option 'feature_choice' must be one of {CHOICES}, got {choice!r}."
        )
    found: dict[str, FeatureMap] = {}
    vector = not isinstance(task.observation_space, gym.spaces.Discrete)
    # The generalizing candidate comes first: the cross-fitted rule decides
    # trust with the first candidate.
    if choice in ("auto", "linear") and vector:
        found["linear"] = LinearFeatures()
    if choice == "auto" and not vector and task.features is not None:
        found["task+bias"] = WithBias(task.features)
    if choice in ("auto", "task") and task.features is not None:
        found["task"] = task.features
    if not found and task.features is None:
        raise ValueError(
            f"Task '{task.env}' has no default feature map; give RM-ENT one with "
            "RMENTOptions(features=...)."
        )
    if not found:
        raise ValueError(
            f"RM-ENT option feature_choice={choice!r} needs vector observations; task "
            f"'{task.env}' has {task.observation_space}. Use feature_choice='task'."
        )
    return found


def choose_features(
    demos: Sequence[Trajectory],
    trusted: np.ndarray,
    options: dict[str, FeatureMap],
    stack: Callable[[FeatureMap], StackedDemos],
    l2: float,
    length: str,
    *,
    seed: int,
    model: PolicyModel = MAX_ENT,
    statistic: str = "transitions",
) -> tuple[str, FeatureMap, dict[str, float]]:
    """Return the best candidate's name, the map fitted to the trusted states, and every score.

    Args:
        demos: All demonstrations.
        trusted: Boolean mask of the demonstrations the map is judged on.
        options: Candidate maps by name (:func:`candidates`), unfitted.
        stack: Stacks all demonstrations under a fitted map, as ``model`` reads them.
        l2: L2 penalty of the fits.
        length: The length rule of the fits.
        seed: Seed of the folds.
        model: The policy model compared (the discrete log-linear one, or the
            Gaussian one of ``Box`` actions).
        statistic: How the held-out log-likelihoods are summarized
            (:func:`rment_plugin.crossfit.heldout_log_likelihood`; ``Box``
            actions use :data:`BOX_STATISTIC`).

    """
    observations = stack_observations([demos[i] for i in np.flatnonzero(trusted)])
    fitted = {name: feature_map.fit(observations) for name, feature_map in options.items()}
    if len(fitted) == 1:
        name, feature_map = next(iter(fitted.items()))
        return name, feature_map, {}
    settings = FitSettings(
        l2=l2,
        length=length,
        folds=CHOICE_FOLDS,
        tol=CHOICE_TOL,
        max_iter=CHOICE_MAX_ITER,
        model=model,
    )
    scores = {
        name: heldout_log_likelihood(
            stack(feature_map), trusted, settings, seed=seed, statistic=statistic
        )
        for name, feature_map in fitted.items()
    }
    best = max(scores, key=lambda name: scores[name])
    return best, fitted[best], scores
