"""The convex inner problem of RM-ENT: a weighted max-ent (multinomial logistic) fit.

With state features ``phi(s)`` crossed with a one-hot action, the max-ent
policy of the paper is ``pi(a|s) = exp(phi(s) · Λ[:, a]) / z(s)``, with
parameters ``Λ`` of shape ``(K, A)``. Demonstration ``d``'s score is its
average log-likelihood

    c_d(Λ) = (1 / T_d) Σ_{t in d} [phi(s_t) · Λ[:, a_t] − log z(s_t)],

and for fixed demonstration weights ``u_d >= 0`` the inner problem is

    min_Λ  −Σ_d u_d c_d(Λ) + (l2 / 2) ||Λ||²,

a weighted multinomial logistic regression: smooth and convex, strictly so
with ``l2 > 0`` (which also keeps ``Λ`` bounded when a demonstration is
perfectly separable). Its exact gradient is
``Φᵀ (v ⊙ (P − Y)) + l2 Λ`` with per-transition weights ``v_n = u_d / T_d``,
the policy's probabilities ``P`` and the one-hot actions ``Y``; SciPy's
L-BFGS-B minimizes it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from rment_plugin.data import StackedDemos

#: Largest ``|logit|`` that ``exp`` takes without a shift (``exp(±300)`` is far inside float64).
SAFE_LOGIT = 300.0


def stabilize(logits: np.ndarray) -> np.ndarray:
    """Shift each row of ``logits`` ``(N, A)`` by its maximum, in place, when ``exp`` needs it.

    A row-wise maximum over a few actions is a slow reduction in NumPy
    (several times the rest of an objective evaluation); two whole-array
    reductions tell whether any logit is large enough to need it.
    """
    if logits.max() > SAFE_LOGIT or logits.min() < -SAFE_LOGIT:
        logits -= logits.max(axis=1, keepdims=True)
    return logits


def row_sums(values: np.ndarray) -> np.ndarray:
    """Row sums of ``values`` ``(N, A)`` as a matrix-vector product (a narrow reduction is slow)."""
    return values @ np.ones(values.shape[1])


def log_softmax(logits: np.ndarray) -> np.ndarray:
    """Return the row-wise log-softmax of ``logits`` ``(N, A)``, computed stably."""
    shifted = stabilize(np.array(logits, dtype=np.float64))
    return shifted - np.log(row_sums(np.exp(shifted)))[:, None]


def log_policy(features: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Return ``log pi(a|s)`` for every row of ``features`` ``(N, K)`` and action, ``(N, A)``."""
    return log_softmax(features @ params)


def transition_log_likelihoods(data: StackedDemos, params: np.ndarray) -> np.ndarray:
    """Return ``log pi(a_n|s_n)`` of every stacked transition, shape ``(N,)``."""
    log_pi = log_policy(data.features, params)
    return log_pi[np.arange(len(data.actions)), data.actions]


def demo_scores(data: StackedDemos, params: np.ndarray) -> np.ndarray:
    """Return every demonstration's average log-likelihood ``c_d(Λ)``, shape ``(D,)``."""
    ll = transition_log_likelihoods(data, params)
    return data.per_demo(ll) / data.lengths


@dataclass(frozen=True)
class InnerFit:
    """The solution of one inner problem.

    Attributes:
        params: The minimizer: ``Λ`` of shape ``(K, A)`` here, the model's own
            parameters for other models (:class:`rment_plugin.gaussian.GaussianParams`).
        value: The objective at ``params``, L2 term included.
        iterations: L-BFGS iterations taken.
        converged: Whether L-BFGS met its tolerance within the iteration limit.
        suboptimality: An upper bound on ``value`` minus the true minimum,
            ``||∇||² / (2 l2)`` (the objective is ``l2``-strongly convex); 0
            for a closed-form fit.

    """

    params: np.ndarray
    value: float
    iterations: int
    converged: bool
    suboptimality: float


class WeightedMaxEnt:
    """The inner problem for one vector of demonstration weights.

    Only transitions of demonstrations with positive weight enter the
    objective, so they are selected once here and every evaluation touches
    nothing else.

    Args:
        data: The stacked demonstrations.
        demo_weights: ``u_d >= 0`` per demonstration, shape ``(D,)``.
        l2: Strength of the L2 penalty ``(l2 / 2) ||Λ||²``.

    """

    def __init__(self, data: StackedDemos, demo_weights: np.ndarray, l2: float) -> None:
        per_step = np.asarray(demo_weights, dtype=np.float64) / data.lengths
        weights = per_step[data.demo]
        rows = np.flatnonzero(weights > 0)
        if len(rows) == len(weights):
            self._features, self._actions, self._weights = data.features, data.actions, weights
        else:
            self._features = data.features[rows]
            self._actions = data.actions[rows]
            self._weights = weights[rows]
        self._shape = (data.n_features, data.n_actions)
        # Positions of the taken actions in the raveled (n, A) logits.
        self._taken = np.arange(len(self._actions)) * data.n_actions + self._actions
        self.l2 = float(l2)

    def value_and_grad(self, flat: np.ndarray) -> tuple[float, np.ndarray]:
        """Return the objective and its exact gradient at the flattened ``Λ``."""
        params = flat.reshape(self._shape)
        logits = stabilize(self._features @ params)
        probs = np.exp(logits)
        norm = row_sums(probs)
        log_likelihood = logits.ravel()[self._taken] - np.log(norm)
        value = -float(self._weights @ log_likelihood) + 0.5 * self.l2 * float(flat @ flat)
        # Residual P − Y, weighted per transition, reusing the probabilities' buffer.
        probs *= (self._weights / norm)[:, None]
        probs.ravel()[self._taken] -= self._weights
        # (Pᵀ Φ)ᵀ reads the (n, K) features in one contiguous pass; Φᵀ P strides them.
        grad = (probs.T @ self._features).T + self.l2 * params
        return value, grad.ravel()

    def solve(self, start: np.ndarray | None, *, tol: float, max_iter: int) -> InnerFit:
        """Minimize with L-BFGS-B from ``start`` (zeros when ``None``).

        Args:
            start: Warm start ``Λ`` of shape ``(K, A)``, or ``None``.
            tol: Tolerance on both the relative decrease and the gradient.
            max_iter: Most L-BFGS iterations.

        """
        x0 = np.zeros(self._shape) if start is None else np.asarray(start, dtype=np.float64)
        result = minimize(
            self.value_and_grad,
            x0.ravel(),
            jac=True,
            method="L-BFGS-B",
            options={"maxiter": max_iter, "ftol": tol, "gtol": tol, "maxcor": 20},
        )
        return InnerFit(
            params=result.x.reshape(self._shape),
            value=float(result.fun),
            iterations=int(result.nit),
            converged=bool(result.success),
            suboptimality=float(result.jac @ result.jac) / (2.0 * self.l2),
        )
