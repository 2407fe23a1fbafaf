"""RM-ENT as a harness learner.

Robust maximum-entropy behavior cloning (Hussein, Crowe, Petrik and Begum,
"Robust Maximum Entropy Behavior Cloning", NeurIPS 2020 Workshop on Robot
Learning) fits a log-linear policy ``pi(a|s) ∝ exp(λ · f(s, a))`` to weighted
demonstrations and chooses the weights ``w_d`` so that the ``M`` trusted
demonstrations are the ones the policy explains best:

    min_{λ, w}  −(1/M) Σ_d w_d c_d(λ)   s.t.  Σ_d w_d = M,  0 <= w_d <= 1,

with ``c_d`` demonstration ``d``'s average log-likelihood. The features are
``f(s, a) = phi(s) ⊗ e_a`` with a state feature map ``phi``: by default
(``feature_choice = "auto"``, :mod:`rment_plugin.choice`) whichever candidate
predicts held-out trusted demonstrations better, the task's default map or
a generalizing one (the standardized observation with a bias for vector
observations, the task's map with a constant feature for categorical ones);
``"task"`` or ``"linear"`` force one.

``M = "auto"`` (the default) decides trust, with discrete actions, by the
cross-fitted rule of :mod:`rment_plugin.trust` (``trust = "crossfit"``): a
demonstration is trusted when a policy fitted to the *other* trusted
demonstrations predicts it better than chance by ``evidence`` nats in total,
and when the trusted demonstrations hold two coherent groups the larger is
kept; the final policy is then fitted to the trusted demonstrations with the
small L2 ``l2``. ``trust = "in-sample"`` is the first implementation's rule
(:mod:`rment_plugin.auto_m`), which a policy that memorizes a short random
rollout's states passes (CartPole, the grid world). Measured, with the
failure modes, in ``benchmarks/results/rment-robust/``.

With ``M`` given, the paper's problem is solved (:mod:`rment_plugin.solver`:
convex L-BFGS inner fits, exact top-M weight steps, restarts, an exchange
pass, exact enumeration for small cases). Choosing the weights and imitating
ask different things of the policy there, so the weights are chosen with a
smoother one (the policy map's ``coarsened()`` and a larger L2: it cannot fit
a wrong demonstration in the states only it visits) and the final policy is
then fitted at those weights with the policy map and a small L2. Both maps
are fitted to the trusted demonstrations' states, refitted when the trusted
set changes.

``Box`` actions (the paper's future-work item) use the linear-Gaussian
max-ent policy of :mod:`rment_plugin.gaussian`: the same search with a
closed-form inner fit, a covariance floor (``floor``), the bounds rule
``bounds`` (``"clip"``, the default, or ``"squash"``) and, for
``M = "auto"``, the in-sample rule with the uniform density over the action
box as chance (``trust = "auto"`` picks it there; the cross-fitted rule runs
on it too, and measured worse). There the candidates are compared as the
final policy uses them (kernels ``widen`` times wider, its L2 ``l2``), and
trust is decided with the task's own map (:func:`_trust_map_name`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np
from threadpoolctl import threadpool_limits

from harness.features import FeatureMap, LinearFeatures
from harness.learner import FitResult, Learner
from harness.task import Task
from rment_plugin.auto_m import solve_auto
from rment_plugin.choice import BOX_STATISTIC, candidates, choose_features
from rment_plugin.crossfit import demo_weights
from rment_plugin.data import StackedDemos, stack_box_demos, stack_demos, stack_observations
from rment_plugin.gaussian import GaussianModel
from rment_plugin.likelihood import WeightedMaxEnt
from rment_plugin.model import MAX_ENT, PolicyModel
from rment_plugin.options import RMENTOptions
from rment_plugin.policy import GaussianPolicy, LogLinearPolicy
from rment_plugin.solver import BLAS_THREADS, solve_top_m
from rment_plugin.trust import crossfit_trust

if TYPE_CHECKING:
    from imitation.data.types import Trajectory

#: Most solves while the feature map is refitted to the trusted demonstrations.
MAX_SOLVES = 3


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
    exchanges of the final exchange pass), ``groups`` (the in-sample
    rule's other coherent groups among the dropped demonstrations: the size
    of the trusted set reached from each,
    :func:`~rment_plugin.auto_m.solve_auto`; empty with ``M`` given or when
    the rule trusts at least as many as it drops), ``n_transitions``,
    ``n_select_features`` and ``n_features`` (of the two feature maps),
    ``solves`` (how often the weights were chosen while the feature maps were
    refitted to the trusted demonstrations, at most ``MAX_SOLVES``), and
    ``policy_iterations`` and ``policy_converged`` of the final policy fit.
    With ``Box`` actions the policy is a
    :class:`~rment_plugin.policy.GaussianPolicy`, ``uniform_score`` is the
    uniform density's ``−Σ log(high − low)``, and the diagnostics add
    ``bounds`` and the fitted ``covariance`` (normalized action units).
    """

    Options = RMENTOptions

    def _fit(self, demos: Sequence[Trajectory], task: Task, *, seed: int) -> FitResult:
        options: RMENTOptions = self.options
        if isinstance(task.action_space, gym.spaces.Box):
            return self._fit_box(demos, task, seed=seed)
        if not isinstance(task.action_space, gym.spaces.Discrete):
            raise ValueError(
                f"RM-ENT needs a discrete or a bounded Box action space; task '{task.env}' "
                f"has {task.action_space}."
            )
        maps = _candidate_maps(task, options)
        n_actions = int(task.action_space.n)
        mass = options.trusted_mass(len(demos))
        with threadpool_limits(limits=BLAS_THREADS, user_api="blas"):
            if mass is None and options.trust_rule(box=False) == "crossfit":
                stack = functools.partial(stack_demos, demos, n_actions=n_actions)
                fitted = self._crossfit(
                    demos,
                    maps,
                    maps,
                    next(iter(maps)),
                    stack,
                    MAX_ENT,
                    choice_l2=options.select_l2,
                    statistic="transitions",
                    seed=seed,
                )
            else:
                fitted = self._paper_problem(demos, maps, n_actions, mass, seed=seed)
        weights, policy_map, policy_weights, diagnostics = fitted
        policy_data = stack_demos(demos, policy_map, n_actions)
        with threadpool_limits(limits=BLAS_THREADS, user_api="blas"):
            policy_fit = WeightedMaxEnt(policy_data, policy_weights, options.l2).solve(
                None, tol=options.tol, max_iter=options.max_iter
            )
        diagnostics.update(
            {
                "M_option": options.M,
                "uniform_score": -math.log(n_actions),
                "n_transitions": int(len(policy_data.actions)),
                "n_features": policy_data.n_features,
                "policy_iterations": policy_fit.iterations,
                "policy_converged": policy_fit.converged,
            }
        )
        return FitResult(
            policy=LogLinearPolicy(policy_map, policy_fit.params, seed),
            weights=weights,
            diagnostics=diagnostics,
        )

    def _fit_box(self, demos: Sequence[Trajectory], task: Task, *, seed: int) -> FitResult:
        """RM-ENT with the linear-Gaussian model of ``Box`` actions (:mod:`rment_plugin.gaussian`).

        The weights come from the paper's problem (``M`` given), the in-sample
        rule or the cross-fitted rule, by the same code as for discrete
        actions with the Gaussian model; the final policy is then fitted at
        those weights with ``l2``, on the state map fitted to the trusted states.
        """
        options: RMENTOptions = self.options
        space = task.action_space
        model = GaussianModel(
            space.low.ravel(), space.high.ravel(), bounds=options.bounds, floor=options.floor
        )
        maps = _candidate_maps(task, options)
        widen = options.widen if options.features is None else 1.0
        policy_maps = {name: feature_map.widened(widen) for name, feature_map in maps.items()}
        mass = options.trusted_mass(len(demos))
        with threadpool_limits(limits=BLAS_THREADS, user_api="blas"):
            if mass is None and options.trust_rule(box=True) == "crossfit":
                stack = functools.partial(stack_box_demos, demos, low=model.low, high=model.high)
                weights, policy_map, policy_weights, diagnostics = self._crossfit(
                    demos,
                    maps,
                    policy_maps,
                    _trust_map_name(maps),
                    stack,
                    model,
                    choice_l2=options.l2,
                    statistic=BOX_STATISTIC,
                    seed=seed,
                )
            else:
                weights, policy_map, diagnostics = self._box_problem(
                    demos, maps, policy_maps, model, mass, seed=seed
                )
                policy_weights = weights
            policy_data = stack_box_demos(demos, policy_map, model.low, model.high)
            policy_fit = model.fit(policy_data, policy_weights, options.l2)
        diagnostics.update(
            {
                "M_option": options.M,
                "bounds": options.bounds,
                "widen": widen,
                "uniform_score": model.chance(policy_data),
                "n_transitions": int(len(policy_data.actions)),
                "n_features": policy_data.n_features,
                "covariance": policy_fit.params.covariance.tolist(),
            }
        )
        return FitResult(
            policy=GaussianPolicy(policy_map, policy_fit.params, model, seed),
            weights=weights,
            diagnostics=diagnostics,
        )

    def _box_problem(
        self,
        demos: Sequence[Trajectory],
        maps: dict[str, FeatureMap],
        policy_maps: dict[str, FeatureMap],
        model: GaussianModel,
        mass: float | None,
        *,
        seed: int,
    ) -> tuple[np.ndarray, FeatureMap, dict]:
        """The paper's problem (or the in-sample rule) with the Gaussian model.

        As in :meth:`_paper_problem`, the selection map is refitted to the
        trusted demonstrations' states and the weights chosen again until the
        trusted set repeats (at most ``MAX_SOLVES`` times). The weights are
        chosen with the trust map (:func:`_trust_map_name`); the policy's map
        is then chosen among ``policy_maps`` (the candidates as the policy
        uses them, kernels widened) on the trusted demonstrations only, and
        fitted to their states, so corrupted ones never sway it. The choice's
        fits are the final policy's (its ``l2``, equal demonstration weights),
        compared by :data:`~rment_plugin.choice.BOX_STATISTIC`.
        """
        options: RMENTOptions = self.options
        settings = options.search_settings()
        trust_name = _trust_map_name(maps)
        select_map = (
            options.select_features
            if options.select_features is not None
            else maps[trust_name].coarsened()
        )
        stack = functools.partial(stack_box_demos, demos, low=model.low, high=model.high)
        trusted = np.ones(len(demos), dtype=bool)
        fitted, solves = None, 0
        while solves < MAX_SOLVES:
            refitted = select_map.fit(stack_observations(_subset(demos, trusted)))
            if refitted is fitted:  # a map that does not depend on the data
                break
            fitted = refitted
            data = stack(fitted)
            if mass is None:
                solution = solve_auto(data, settings, seed=seed, model=model)
            else:
                solution = solve_top_m(data, mass, settings, seed=seed, model=model)
            solves += 1
            if np.array_equal(solution.weights > 0, trusted):
                break
            trusted = solution.weights > 0
        weights = solution.weights / solution.mass
        name, policy_map, choice_scores = choose_features(
            demos,
            weights > 0,
            policy_maps,
            stack,
            options.l2,
            "average",
            seed=seed,
            model=model,
            statistic=BOX_STATISTIC,
        )
        diagnostics = {
            "M": solution.mass,
            "trust": "in-sample" if mass is None else "given",
            "features": name,
            "feature_scores": choice_scores,
            "trust_features": trust_name,
            "scores": solution.scores.tolist(),
            "objective": solution.objective,
            "method": solution.method,
            "starts": solution.starts,
            "screened_out": solution.screened_out,
            "rounds": solution.rounds,
            "inner_fits": solution.inner_fits,
            "swaps": solution.swaps,
            "groups": list(solution.groups),
            "solves": solves,
            "n_select_features": data.n_features,
        }
        return weights, policy_map, diagnostics

    def _crossfit(
        self,
        demos: Sequence[Trajectory],
        maps: dict[str, FeatureMap],
        policy_maps: dict[str, FeatureMap],
        trust_name: str,
        stack: Callable[[FeatureMap], StackedDemos],
        model: PolicyModel,
        *,
        choice_l2: float,
        statistic: str,
        seed: int,
    ) -> tuple[np.ndarray, FeatureMap, np.ndarray, dict]:
        """``M = "auto"`` by the cross-fitted rule (:mod:`rment_plugin.trust`), with either model.

        Trust is decided with the map ``trust_name`` (with discrete actions the
        first candidate, the linear map when the observations are vectors: few
        parameters, so its held-out scores are sharp, and cheap; with ``Box``
        actions :func:`_trust_map_name`). The policy's map is then chosen among
        ``policy_maps`` (``maps`` as the policy uses them) on the trusted
        demonstrations, where a corrupted majority cannot sway the choice, with
        fits of L2 ``choice_l2`` and the held-out ``statistic``.
        """
        options: RMENTOptions = self.options
        data = stack(maps[trust_name].fit(stack_observations(demos)))
        trust = crossfit_trust(data, options.trust_settings(model), seed=seed)
        trusted = trust.trusted
        m = float(trusted.sum())
        name, policy_map, choice_scores = choose_features(
            demos,
            trusted,
            policy_maps,
            stack,
            choice_l2,
            options.length,
            seed=seed,
            model=model,
            statistic=statistic,
        )
        policy_data = stack(policy_map)
        per_step = trust.gains if options.length == "average" else trust.gains / data.lengths
        diagnostics = {
            "M": m,
            "trust": "crossfit",
            "features": name,
            "feature_scores": choice_scores,
            "scores": (per_step + model.chance(data)).tolist(),
            "gains": trust.gains.tolist(),
            "split_gain": trust.split_gain,
            "split_dropped": trust.split_dropped,
            "rounds": trust.rounds,
            "inner_fits": trust.inner_fits,
            "iterations": trust.iterations,
            "trust_features": trust_name,
            "n_select_features": data.n_features,
        }
        return (
            trusted / m,
            policy_map,
            demo_weights(policy_data, trusted, options.length),
            diagnostics,
        )

    def _paper_problem(
        self,
        demos: Sequence[Trajectory],
        maps: dict[str, FeatureMap],
        n_actions: int,
        mass: float | None,
        *,
        seed: int,
    ) -> tuple[np.ndarray, FeatureMap, np.ndarray, dict]:
        """The paper's problem for a given ``M`` (or the in-sample automatic rule)."""
        options: RMENTOptions = self.options
        settings = options.search_settings()
        # Data-driven feature maps (standardization, RBF grid range) should
        # describe the states of the demonstrations the policy imitates, not
        # those of rejected ones (random rollouts can outnumber the expert's
        # states), so they are refitted on the trusted demonstrations and the
        # weights chosen again until the trusted set repeats.
        trusted = np.ones(len(demos), dtype=bool)
        stack = functools.partial(stack_demos, demos, n_actions=n_actions)
        fitted, solves = None, 0
        while solves < MAX_SOLVES:
            name, policy_map, choice_scores = choose_features(
                demos, trusted, maps, stack, options.select_l2, "average", seed=seed
            )
            select_map = (
                options.select_features
                if options.select_features is not None
                else maps[name].coarsened()
            )
            refitted = select_map.fit(stack_observations(_subset(demos, trusted)))
            if refitted is fitted:  # a map that does not depend on the data
                break
            fitted = refitted
            data = stack(fitted)
            if mass is None:
                solution = solve_auto(data, settings, seed=seed)
            else:
                solution = solve_top_m(data, mass, settings, seed=seed)
            solves += 1
            if np.array_equal(solution.weights > 0, trusted):
                break
            trusted = solution.weights > 0
        m = solution.mass
        # The policy: the (finer) policy map, fitted to the trusted states, and
        # the small L2, at the chosen weights.
        policy_map = maps[name].fit(stack_observations(_subset(demos, solution.weights > 0)))
        diagnostics = {
            "M": m,
            "trust": "in-sample" if mass is None else "given",
            "features": name,
            "feature_scores": choice_scores,
            "scores": solution.scores.tolist(),
            "objective": solution.objective,
            "method": solution.method,
            "starts": solution.starts,
            "screened_out": solution.screened_out,
            "rounds": solution.rounds,
            "inner_fits": solution.inner_fits,
            "iterations": solution.iterations,
            "unconverged": solution.unconverged,
            "swaps": solution.swaps,
            "groups": list(solution.groups),
            "solves": solves,
            "n_select_features": data.n_features,
        }
        return solution.weights / m, policy_map, solution.weights / m, diagnostics


def _candidate_maps(task: Task, options: RMENTOptions) -> dict[str, FeatureMap]:
    """The state maps RM-ENT may use, by name: the given one, else :func:`candidates`.

    A ``Box`` task without a default map gets the linear map (the Gaussian
    policy is then linear in the state) where the discrete learner would
    raise. With ``Box`` actions the candidates are compared as the policy
    uses them, kernels widened (:meth:`RMENT._fit_box`).
    """
    if options.features is not None:
        return {"given": options.features}
    box = isinstance(task.action_space, gym.spaces.Box)
    if box and task.features is None and options.feature_choice in ("auto", "task"):
        return {"linear": LinearFeatures()}
    return candidates(task, options.feature_choice)


def _trust_map_name(maps: dict[str, FeatureMap]) -> str:
    """The candidate that decides trust with ``Box`` actions: the task's map when offered.

    Measured on the development seeds (100, 101; Pendulum, 10 clean + 4
    mirrored): chosen on all demonstrations, the linear map wins the held-out
    comparison and then cannot tell the mirrored torques from the expert's
    (AUROC 0.38-0.60), where the task's Fourier map drops all four.
    """
    return "task" if "task" in maps else next(iter(maps))


def _subset(demos: Sequence[Trajectory], keep: np.ndarray) -> list[Trajectory]:
    return [demos[i] for i in np.flatnonzero(keep)]
