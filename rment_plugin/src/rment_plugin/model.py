"""The policy model the RM-ENT search fits: what differs between action spaces.

The outer search (:mod:`rment_plugin.solver`, :mod:`rment_plugin.auto_m`)
needs four things of a model and nothing else: fit it to weighted
demonstrations, score each demonstration by its average log-likelihood
``c_d``, the penalty a trusted demonstration pays in the automatic rule, and
the chance level (the log-density of the maximum-entropy policy, which knows
nothing about the task). :class:`PolicyModel` states them;
:class:`MaxEntModel` is the discrete log-linear model of
:mod:`rment_plugin.likelihood` and :class:`rment_plugin.gaussian.GaussianModel`
the one for ``Box`` actions. The top-M step, restarts, enumeration and the
exchange pass, and the cross-fitted trust rule (:mod:`rment_plugin.crossfit`,
:mod:`rment_plugin.trust`), are written once against this interface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from rment_plugin.data import StackedDemos
from rment_plugin.likelihood import (
    InnerFit,
    WeightedMaxEnt,
    demo_scores,
    transition_log_likelihoods,
)


class PolicyModel(Protocol):
    """What the search asks of a policy model."""

    def fit(
        self,
        data: StackedDemos,
        demo_weights: np.ndarray,
        l2: float,
        start: Any,
        *,
        tol: float,
        max_iter: int,
    ) -> InnerFit:
        """Minimize ``−Σ_d u_d c_d + penalty`` for weights ``u_d >= 0`` summing to 1."""
        ...

    def demo_scores(self, data: StackedDemos, params: Any) -> np.ndarray:
        """Return every demonstration's average log-likelihood ``c_d``, shape ``(D,)``."""
        ...

    def transition_log_likelihoods(self, data: StackedDemos, params: Any) -> np.ndarray:
        """Return ``log pi(a_n|s_n)`` of every stacked transition, shape ``(N,)``."""
        ...

    def penalty(self, params: Any, l2: float) -> float:
        """Return the regularization term of the inner objective at ``params``."""
        ...

    def chance(self, data: StackedDemos) -> float:
        """Return the per-step log-likelihood of the maximum-entropy (chance) policy."""
        ...


@dataclass(frozen=True)
class MaxEntModel:
    """The paper's log-linear policy over discrete actions (:mod:`rment_plugin.likelihood`)."""

    def fit(
        self,
        data: StackedDemos,
        demo_weights: np.ndarray,
        l2: float,
        start: np.ndarray | None,
        *,
        tol: float,
        max_iter: int,
    ) -> InnerFit:
        """Solve the weighted multinomial logistic regression with L-BFGS."""
        return WeightedMaxEnt(data, demo_weights, l2).solve(start, tol=tol, max_iter=max_iter)

    def demo_scores(self, data: StackedDemos, params: np.ndarray) -> np.ndarray:
        """Average log-likelihood per step of each demonstration."""
        return demo_scores(data, params)

    def transition_log_likelihoods(self, data: StackedDemos, params: np.ndarray) -> np.ndarray:
        """``log pi(a_n|s_n)`` of every transition."""
        return transition_log_likelihoods(data, params)

    def penalty(self, params: np.ndarray, l2: float) -> float:
        """``(l2 / 2) ||Λ||²``."""
        return 0.5 * l2 * float(np.sum(params * params))

    def chance(self, data: StackedDemos) -> float:
        """``−log |A|``: the uniform policy over the actions."""
        return -math.log(data.n_actions)


#: The discrete model, the search's default.
MAX_ENT = MaxEntModel()
