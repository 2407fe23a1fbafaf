"""RM-ENT as a harness learner.

Robust maximum-entropy behavior cloning (Hussein, Crowe, Petrik and Begum,
"Robust Maximum Entropy Behavior Cloning", NeurIPS 2020 Workshop on Robot
Learning) fits a log-linear policy ``pi(a|s) ∝ exp(λ · f(s, a))`` to weighted
demonstrations and chooses the weights ``w_d`` so that the ``M`` trusted
demonstrations are the ones the policy explains best:

    min_{λ, w}  −(1/M) Σ_d w_d c_d(λ)   s.t.  Σ_d w_d = M,  0 <= w_d <= 1,

with ``c_d`` demonstration ``d``'s average log-likelihood. The features are
``f(s, a) = phi(s) ⊗ e_a`` with the task's state feature map ``phi``.

Choosing the weights and imitating ask different things of the policy, so
the weights are chosen with a smoother one (``phi.coarsened()`` and a larger
L2: it cannot fit a wrong demonstration in the states only it visits) and the
final policy is then fitted at those weights with ``phi`` and a small L2 (it
must be precise). Both feature maps are fitted to the trusted demonstrations'
states, refitted when the trusted set changes.
:mod:`rment_plugin.solver` solves the problem (convex L-BFGS inner fits,
exact top-M weight steps, restarts, exact enumeration for small cases);
:mod:`rment_plugin.auto_m` chooses ``M`` when the user does not give it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np
from threadpoolctl import threadpool_limits

from harness.features import FeatureMap
from harness.learner import FitResult, Learner
from harness.options import OptionError
from harness.task import Task
from rment_plugin.auto_m import solve_auto
from rment_plugin.data import stack_demos, stack_observations
from rment_plugin.likelihood import WeightedMaxEnt
from rment_plugin.policy import LogLinearPolicy
from rment_plugin.solver import BLAS_THREADS, SearchSettings, solve_top_m

if TYPE_CHECKING:
    from imitation.data.types import Trajectory

#: Most solves while the feature map is refitted to the trusted demonstrations.
MAX_SOLVES = 3


@dataclass(frozen=True)
class RMENTOptions:
    """Hyperparameters of RM-ENT.

    Attributes:
        M: How many demonstrations to trust: a count (an int ``>= 1``), a
            fraction of the demonstrations (a float in ``(0, 1]``; ``M``
            need not come out whole, the marginal demonstration then gets a
            fractional weight), or ``"auto"`` to choose it from the data
            (:mod:`rment_plugin.auto_m`).
        l2: L2 penalty ``(l2 / 2) ||λ||²`` of the final policy, fitted to the
            chosen weights; keeps the parameters finite when a demonstration
            is perfectly separable. Larger values fit faster but blur the
            policy: on MountainCar 1e-4 loses up to 11% of the expert's
            normalized return that 1e-5 keeps.
        select_l2: L2 penalty of the fits that choose the weights. Choosing
            needs a smoother policy than imitating: a nearly unregularized one
            can fit a wrong demonstration in the states only it visits
            (on MountainCar, 5 of 6 flipped demonstrations beat chance with
            1e-5), while a smoother one has to agree with the majority there.
        restarts: Most single-demonstration starts of the alternation (every
            demonstration is a start up to this many; a seeded sample beyond,
            so the fit time stays linear in the data). Each start is screened
            with cheap loose fits first, and the best end point is followed by
            the exchange pass (:mod:`rment_plugin.solver`).
        exact_limit: Enumerate every candidate weight vertex (exact global
            optimum) when there are at most this many.
        tol: L-BFGS tolerance on the relative decrease and the gradient.
        max_iter: Most L-BFGS iterations per inner fit.
        max_rounds: Most alternation rounds per start.
        features: State feature map ``phi`` of the policy (unfitted); ``None``
            uses the task's default. Settable from Python, not from ``--opt``.
        select_features: Feature map of the fits that choose the weights;
            ``None`` uses ``features.coarsened()`` (for the same reason as
            ``select_l2``: with the 15 x 15 RBF grid a pair of flipped
            MountainCar demonstrations can outvote one clean one locally; with
            the 7 x 7 grid they cannot). Settable from Python only.

    """

    M: int | float | str = "auto"
    l2: float = 1e-5
    select_l2: float = 1e-3
    restarts: int = 20
    exact_limit: int = 512
    tol: float = 1e-8
    max_iter: int = 1000
    max_rounds: int = 50
    features: FeatureMap | None = None
    select_features: FeatureMap | None = None

    def __post_init__(self) -> None:
        m = self.M
        if isinstance(m, str):
            if m != "auto":
                raise OptionError(_m_message(m))
        elif isinstance(m, bool) or not isinstance(m, int | float):
            raise OptionError(_m_message(m))
        elif isinstance(m, int) and m < 1:
            raise OptionError(_m_message(m))
        elif isinstance(m, float) and not 0.0 < m <= 1.0:
            raise OptionError(_m_message(m) + " A count must be given as an integer.")
        for name in ("l2", "select_l2"):
            if getattr(self, name) <= 0:
                raise OptionError(
                    f"RM-ENT option '{name}' must be positive, got {getattr(self, name)}."
                )
        if self.restarts < 0 or self.exact_limit < 0:
            raise OptionError("RM-ENT options 'restarts' and 'exact_limit' must be >= 0.")
        if self.tol <= 0 or self.max_iter < 1 or self.max_rounds < 1:
            raise OptionError(
                "RM-ENT options 'tol' must be positive and 'max_iter', 'max_rounds' >= 1."
            )

    def trusted_mass(self, n_demos: int) -> float | None:
        """Return ``M`` for ``n_demos`` demonstrations, ``None`` when it is chosen automatically.

        Raises:
            ValueError: A count larger than the number of demonstrations.

        """
        if self.M == "auto":
            return None
        if isinstance(self.M, int):
            if self.M > n_demos:
                raise ValueError(
                    f"RM-ENT option M={self.M} exceeds the {n_demos} demonstrations given."
                )
            return float(self.M)
        return float(self.M) * n_demos


def _m_message(value: object) -> str:
    return (
        "RM-ENT option 'M' must be a count (an integer >= 1), a fraction in (0, 1] "
        f"or 'auto'; got {value!r}."
    )


class RMENT(Learner):
    """RM-ENT: robust max-ent behavior cloning that weights out wrong demonstrations.

    The fit result's ``weights`` are ``w_d / M`` (the paper's table: 0.5 for
    each of two trusted demonstrations, 0 for a dropped one). Its
    ``diagnostics`` say why: ``scores`` (each demonstration's ``c_d`` under
    the learned policy; with ``M = "auto"`` a demonstration is trusted when its
    score beats ``uniform_score`` = ``−log |A|``), ``M`` (the trusted mass,
    chosen or given), ``M_option``, ``objective``, ``method`` (``enumeration``
    or ``alternation``), ``starts`` and ``screened_out`` (restarts tried and
    dropped after screening), ``rounds``, ``inner_fits``, ``iterations``
    (L-BFGS, over all fits), ``unconverged``, ``swaps`` (improving
    exchanges of the final exchange pass), ``n_transitions``,
    ``n_select_features`` and ``n_features`` (of the two feature maps),
    ``solves`` (how often the weights were chosen while the feature maps were
    refitted to the trusted demonstrations, at most ``MAX_SOLVES``), and
    ``policy_iterations`` and ``policy_converged`` of the final policy fit.
    """

    Options = RMENTOptions

    def _fit(self, demos: Sequence[Trajectory], task: Task, *, seed: int) -> FitResult:
        options: RMENTOptions = self.options
        if not isinstance(task.action_space, gym.spaces.Discrete):
            raise ValueError(
                f"RM-ENT needs a discrete action space; task '{task.env}' has {task.action_space}."
            )
        feature_map = options.features if options.features is not None else task.features
        if feature_map is None:
            raise ValueError(
                f"Task '{task.env}' has no default feature map; give RM-ENT one with "
                "RMENTOptions(features=...)."
            )
        n_actions = int(task.action_space.n)
        settings = SearchSettings(
            l2=options.select_l2,
            tol=options.tol,
            max_iter=options.max_iter,
            max_rounds=options.max_rounds,
            restarts=options.restarts,
            exact_limit=options.exact_limit,
        )
        mass = options.trusted_mass(len(demos))
        select_map = (
            options.select_features
            if options.select_features is not None
            else feature_map.coarsened()
        )
        # Data-driven feature maps (standardization, RBF grid range) should
        # describe the states of the demonstrations the policy imitates, not
        # those of rejected ones (random rollouts can outnumber the expert's
        # states), so they are refitted on the trusted demonstrations and the
        # weights chosen again until the trusted set repeats.
        trusted = np.ones(len(demos), dtype=bool)
        fitted, solves = None, 0
        while solves < MAX_SOLVES:
            refitted = select_map.fit(stack_observations(_subset(demos, trusted)))
            if refitted is fitted:  # a map that does not depend on the data
                break
            fitted = refitted
            data = stack_demos(demos, fitted, n_actions)
            if mass is None:
                solution = solve_auto(data, settings, seed=seed)
            else:
                solution = solve_top_m(data, mass, settings, seed=seed)
            solves += 1
            if np.array_equal(solution.weights > 0, trusted):
                break
            trusted = solution.weights > 0
        m = solution.mass
        # The policy: the task's (finer) features, fitted to the trusted states,
        # and the small L2, at the chosen weights.
        policy_map = feature_map.fit(stack_observations(_subset(demos, solution.weights > 0)))
        policy_data = stack_demos(demos, policy_map, n_actions)
        with threadpool_limits(limits=BLAS_THREADS, user_api="blas"):
            policy_fit = WeightedMaxEnt(policy_data, solution.weights / m, options.l2).solve(
                None, tol=options.tol, max_iter=options.max_iter
            )
        diagnostics = {
            "M": m,
            "M_option": options.M,
            "scores": solution.scores.tolist(),
            "uniform_score": -math.log(n_actions),
            "objective": solution.objective,
            "method": solution.method,
            "starts": solution.starts,
            "screened_out": solution.screened_out,
            "rounds": solution.rounds,
            "inner_fits": solution.inner_fits,
            "iterations": solution.iterations,
            "unconverged": solution.unconverged,
            "swaps": solution.swaps,
            "n_transitions": int(len(data.actions)),
            "n_select_features": data.n_features,
            "n_features": policy_data.n_features,
            "solves": solves,
            "policy_iterations": policy_fit.iterations,
            "policy_converged": policy_fit.converged,
        }
        return FitResult(
            policy=LogLinearPolicy(policy_map, policy_fit.params, seed),
            weights=solution.weights / m,
            diagnostics=diagnostics,
        )


def _subset(demos: Sequence[Trajectory], keep: np.ndarray) -> list[Trajectory]:
    return [demos[i] for i in np.flatnonzero(keep)]
