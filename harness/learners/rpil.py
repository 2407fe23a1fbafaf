"""R-PIL: robust policy imitation by EM over an expert and an adversary.

Crowe et al., "Robust policy imitation" (reference code: github.com/brendanjcrowe/RPIL,
``src/mixture_of_logistic_models.py``, class ``AdversarialLogits``). Each
demonstration ``d`` comes either from the expert, a multinomial logistic
regression ``pi_e(a|s)`` on the raw observation with an intercept, or from an
adversary that scores a step by ``1 - pi_e(a|s)``. With prior share ``p`` of
expert demonstrations, EM alternates

* E-step: ``r_d = p L_d / (p L_d + (1 - p) A_d)`` with
  ``L_d = prod_t pi_e(a_t|s_t)`` and ``A_d = prod_t (1 - pi_e(a_t|s_t))``;
* M-step: refit ``pi_e`` with every step of ``d`` weighted by ``r_d``,

starting from the unweighted fit. The policy is ``pi_e``; the demonstration
weights are the responsibilities ``r_d``.

Departures from the reference, each for a stated reason:

* The E-step is computed in log space (sums of log-probabilities and a
  logistic of their difference). The reference multiplies raw probabilities,
  which underflows to 0/0 on demonstrations of a few hundred steps.
* ``log(1 - pi_e)`` is a log-sum-exp over the other actions' logits, exact
  where ``pi_e`` rounds to 1.
* The M-step is our own weighted multinomial logistic regression (SciPy's
  L-BFGS with the exact gradient, warm-started from the previous M-step)
  instead of scikit-learn's; unpenalized by default like the reference's,
  with an optional L2 penalty ``l2``.
* EM stops when no responsibility moves by more than ``tol`` (the reference
  always runs 100 iterations; ``max_iter`` defaults to that).

Discrete actions only: the adversary's score ``1 - pi_e(a|s)`` is the
probability of the other actions, which has no counterpart for a density
over a ``Box``; a continuous task raises an error naming the space.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import minimize
from scipy.special import expit, log_softmax, logsumexp

from harness.learner import FitResult, Learner
from harness.learners.policies import SoftmaxPolicy, Standardization
from harness.learners.transitions import (
    demo_transitions,
    encode_observations,
    require_supported_spaces,
)
from harness.task import Task

if TYPE_CHECKING:
    from imitation.data.types import Trajectory


@dataclass(frozen=True)
class RPILOptions:
    """Options of R-PIL.

    Attributes:
        prior: Prior share ``p`` of expert demonstrations, in ``(0, 1)``, or
            ``"auto"``: re-estimated after every E-step as the mean
            responsibility (EM's maximum-likelihood update of a mixture
            weight), kept within ``[1/(2D), 1 - 1/(2D)]`` so that neither
            source is ruled out. The default 0.5 is the uninformed prior and
            equals the reference's ``M/N`` on its 10 + 10 benchmark. It shifts
            each demonstration's log-odds by ``log(p / (1 - p))`` only, small
            against the summed log-likelihoods of demonstrations of a hundred
            steps or more, so the choice matters only for short demonstrations.
        l2: L2 penalty ``(l2 / 2) ||W||²`` on the coefficients (not the
            intercept), against a loss that is a weighted mean over steps.
            Default 0, the reference's unpenalized fit: on raw observations a
            penalty weighs features of different scales unevenly (CartPole's
            pole angle needs coefficients in the hundreds: with 1e-4 the clone of
            a linear controller agrees with it on 81% of its states, unpenalized
            on 100%). On separable data the
            L-BFGS iteration limit bounds the coefficients, and the log-space
            E-step stays finite where probabilities round to 0 or 1.
        max_iter: Most EM iterations (the reference runs 100).
        tol: EM stops when no responsibility changes by more than this.
        lbfgs_max_iter: Most L-BFGS iterations per M-step.
        lbfgs_tol: L-BFGS tolerance on the gradient and the relative decrease.

    """

    prior: float | str = 0.5
    l2: float = 0.0
    max_iter: int = 100
    tol: float = 1e-6
    lbfgs_max_iter: int = 500
    lbfgs_tol: float = 1e-8

    def __post_init__(self) -> None:
        if self.prior != "auto" and (isinstance(self.prior, str) or not 0 < float(self.prior) < 1):
            raise ValueError(f"prior must lie in (0, 1) or be 'auto', got {self.prior!r}.")
        if self.l2 < 0:
            raise ValueError(f"l2 must be >= 0, got {self.l2}.")
        if self.max_iter < 1:
            raise ValueError(f"max_iter must be >= 1, got {self.max_iter}.")


def log_demonstrated(
    params: np.ndarray, features: np.ndarray, actions: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``log pi_e(a_t|s_t)`` and ``log(1 - pi_e(a_t|s_t))`` per step.

    Args:
        params: Coefficients and intercept, shape ``(|A|, d + 1)`` (last column).
        features: Encoded observations ``(N, d)``.
        actions: Demonstrated actions ``(N,)``.

    """
    log_probs = log_softmax(features @ params[:, :-1].T + params[:, -1], axis=1)
    rows = np.arange(len(actions))
    log_expert = log_probs[rows, actions]
    log_probs[rows, actions] = -np.inf
    return log_expert, logsumexp(log_probs, axis=1)


def responsibilities(
    log_expert: np.ndarray,
    log_adversary: np.ndarray,
    demo_of_step: np.ndarray,
    n_demos: int,
    prior: float,
) -> np.ndarray:
    """The E-step: each demonstration's posterior probability of the expert source.

    Args:
        log_expert: ``log pi_e(a_t|s_t)`` per step ``(N,)``.
        log_adversary: The adversary's log-score of each step ``(N,)``.
        demo_of_step: Index of the demonstration each step belongs to ``(N,)``.
        n_demos: Number of demonstrations D.
        prior: Prior share ``p`` of the expert source, in ``(0, 1)``.

    Returns:
        ``r_d``, shape ``(D,)``: the logistic of the log-odds
        ``log p - log(1 - p) + sum_t log pi_e - sum_t log adversary``.

    """
    expert = np.bincount(demo_of_step, weights=log_expert, minlength=n_demos)
    adversary = np.bincount(demo_of_step, weights=log_adversary, minlength=n_demos)
    return expit(np.log(prior) - np.log1p(-prior) + expert - adversary)


def fit_weighted_logistic(
    features: np.ndarray,
    actions: np.ndarray,
    sample_weights: np.ndarray,
    n_actions: int,
    *,
    l2: float,
    start: np.ndarray,
    max_iter: int,
    tol: float,
) -> np.ndarray:
    """Fit a multinomial logistic regression to weighted pairs with L-BFGS.

    Minimizes ``sum_i w_i (-log pi(a_i|s_i)) / sum_i w_i + (l2 / 2) ||W||²``
    (the intercept unpenalized) with its exact gradient.

    Args:
        features: Encoded observations ``(N, d)``.
        actions: Actions ``(N,)``.
        sample_weights: Nonnegative weight per pair ``(N,)``, not all zero.
        n_actions: Number of actions ``|A|``.
        l2: Penalty weight on the coefficients.
        start: Initial parameters ``(|A|, d + 1)``.
        max_iter: Most L-BFGS iterations.
        tol: L-BFGS tolerance.

    Returns:
        The fitted parameters ``(|A|, d + 1)``, coefficients then intercept.

    """
    design = np.hstack([features, np.ones((len(features), 1))])
    weights = sample_weights / sample_weights.sum()
    onehot = np.zeros((len(actions), n_actions))
    onehot[np.arange(len(actions)), actions] = 1.0
    penalized = np.ones_like(start)
    penalized[:, -1] = 0.0

    def objective(flat: np.ndarray) -> tuple[float, np.ndarray]:
        params = flat.reshape(start.shape)
        logits = design @ params.T
        log_norm = logsumexp(logits, axis=1)
        loss = weights @ (log_norm - logits[np.arange(len(actions)), actions])
        residual = (np.exp(logits - log_norm[:, None]) - onehot) * weights[:, None]
        grad = residual.T @ design + l2 * penalized * params
        return float(loss + 0.5 * l2 * np.sum((penalized * params) ** 2)), grad.ravel()

    solution = minimize(
        objective,
        start.ravel(),
        jac=True,
        method="L-BFGS-B",
        options={"maxiter": max_iter, "ftol": tol, "gtol": tol},
    )
    return solution.x.reshape(start.shape)


class RPIL(Learner):
    """R-PIL (Crowe et al.): EM over an expert logistic regression and its complement."""

    Options = RPILOptions

    def _fit(self, demos: Sequence[Trajectory], task: Task, *, seed: int) -> FitResult:
        opts = self.options
        n_actions = require_supported_spaces(task, "R-PIL")
        observations, actions = demo_transitions(
            demos, task, subsample=1, rng=np.random.default_rng(seed)
        )
        features = encode_observations(observations, task.observation_space)
        lengths = [len(t.acts) for t in demos]
        demo_of_step = np.repeat(np.arange(len(demos)), lengths)
        auto = opts.prior == "auto"
        prior = 0.5 if auto else float(opts.prior)
        prior_bounds = (0.5 / len(demos), 1 - 0.5 / len(demos))

        def m_step(step_weights: np.ndarray, start: np.ndarray) -> np.ndarray:
            return fit_weighted_logistic(
                features,
                actions,
                step_weights,
                n_actions,
                l2=opts.l2,
                start=start,
                max_iter=opts.lbfgs_max_iter,
                tol=opts.lbfgs_tol,
            )

        params = m_step(np.ones(len(actions)), np.zeros((n_actions, features.shape[1] + 1)))
        resp = np.ones(len(demos))
        change = np.inf
        iterations = 0
        while iterations < opts.max_iter and change > opts.tol:
            iterations += 1
            log_expert, log_adversary = log_demonstrated(params, features, actions)
            new_resp = responsibilities(log_expert, log_adversary, demo_of_step, len(demos), prior)
            change = float(np.max(np.abs(new_resp - resp)))
            resp = new_resp
            if auto:
                prior = float(np.clip(resp.mean(), *prior_bounds))
            if resp.sum() <= 0:
                break  # every demonstration went to the adversary: nothing to refit.
            params = m_step(resp[demo_of_step], params)

        identity = Standardization(np.zeros(features.shape[1]), np.ones(features.shape[1]))
        policy = SoftmaxPolicy(
            task.observation_space, identity, [(params[:, :-1], params[:, -1])], seed
        )
        return FitResult(
            policy=policy,
            weights=resp,
            diagnostics={
                "responsibilities": resp.tolist(),
                "iterations": iterations,
                "converged": bool(change <= opts.tol),
                "last_change": change,
                "prior": prior,
            },
        )
