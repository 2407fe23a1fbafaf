"""RM-ENT's policy model for ``Box`` actions: a linear-Gaussian max-ent policy.

The maximum-entropy policy whose features are linear in the action ``y`` and
its outer product ``y yᵀ`` (with state features ``phi(s)``) is a Gaussian,

    pi(y|s) = N(y; Wᵀ phi(s), Σ),

with a mean linear in the state features and a covariance shared by all
states. For fixed demonstration weights (per transition ``v_n = u_d / T_d``,
``Σ_n v_n = 1``) the inner problem

    min_{W, Σ}  −Σ_d u_d c_d(W, Σ) + (l2 / 2) tr(W Σ⁻¹ Wᵀ),   Σ ⪰ σ_min² I,

has a closed-form solution: the mean map is weighted ridge regression,
``W = (Φᵀ V Φ + l2 I)⁻¹ Φᵀ V Y`` (whatever ``Σ``, because the ridge is
measured in ``Σ``'s metric, which is what keeps the fit closed form), and the
covariance is the weighted residual covariance plus the ridge term,
``S = Rᵀ V R + l2 Wᵀ W``, with its eigenvalues raised to the floor
``σ_min²`` (the constrained maximum-likelihood covariance keeps ``S``'s
eigenvectors). ``c_d`` is the average Gaussian log-likelihood of
demonstration ``d``'s actions, so the search of :mod:`rment_plugin.solver`
applies unchanged.

Why a floor
-----------
The likelihood is unbounded as ``Σ`` shrinks: a demonstration (or a set of
them) that a linear map explains exactly, such as a linear controller's
unsaturated actions or a single short rollout with as many features as
steps, would score ``+∞`` and win every comparison. The floor
``σ_min = floor`` (default 0.01) is measured in the normalized action box
``[−1, 1]`` per dimension, i.e. 1% of the half-range: action precision below
it does not matter for control (and float32 actions round at 1e-7), and it
caps a perfectly fitted step's gain over chance at
``log(2 / σ_min) − ½ log(2π) ≈ 4.4`` nats per action dimension.

Bounded actions
---------------
The model works in the normalized box ``ã = (a − c) / h`` (``c`` the
centre, ``h`` the half-range of the box), and ``bounds`` says how the
Gaussian meets the bounds:

* ``"clip"``: ``y = ã`` and the policy's actions are clipped to the box when
  played (greedy = the clipped mean). Simple, but the density wastes the mass
  outside the box and a saturated expert's actions piled up at a bound look
  like a pulled-in mean with a wide covariance.
* ``"squash"``: ``a = c + h tanh(y)``, the Gaussian lives on the unbounded
  ``y = atanh(ã)`` and the density of ``a`` includes the Jacobian
  ``Π_j h_j (1 − ã_j²)``; actions at a bound are moved :data:`SQUASH_EDGE`
  inside it first (``atanh(±1)`` is infinite). Still closed form: the
  Jacobian does not depend on the parameters. Greedy = ``c + h tanh(mean)``.

Both densities are densities of ``a`` on the box, so they compare with the
chance level ``−Σ_j log(high_j − low_j)`` (the uniform density over the box).
The measured comparison of the two rules is in the plugin's README.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rment_plugin.data import StackedDemos
from rment_plugin.likelihood import InnerFit

#: The values of the ``bounds`` option.
BOUND_RULES = ("clip", "squash")
#: How far inside the normalized box ``[−1, 1]`` the squash rule moves actions
#: at a bound: ``atanh(1 − 1e-3) ≈ 3.8``, about four standard deviations of a
#: unit Gaussian, so a saturated action is extreme but finite.
SQUASH_EDGE = 1e-3
#: Default covariance floor ``σ_min``, in normalized action units (see module docstring).
DEFAULT_FLOOR = 0.01


@dataclass(frozen=True)
class GaussianParams:
    """Parameters of the linear-Gaussian policy in the model's action space ``y``.

    Attributes:
        mean_map: ``W``, shape ``(K, A)``; the mean is ``phi(s) @ W``.
        covariance: ``Σ``, shape ``(A, A)``, eigenvalues at least the floor squared.

    """

    mean_map: np.ndarray
    covariance: np.ndarray


@dataclass(frozen=True)
class GaussianModel:
    """The linear-Gaussian policy model over a bounded ``Box`` (module docstring).

    Attributes:
        low: Lower bounds of the action box, shape ``(A,)``.
        high: Upper bounds, shape ``(A,)``, each above its lower bound.
        bounds: ``"clip"`` or ``"squash"``.
        floor: ``σ_min``, the covariance floor's standard deviation in
            normalized action units (``(0, 1)``).

    """

    low: np.ndarray
    high: np.ndarray
    bounds: str = "clip"
    floor: float = DEFAULT_FLOOR

    def __post_init__(self) -> None:
        low, high = np.asarray(self.low, np.float64), np.asarray(self.high, np.float64)
        if low.shape != high.shape or low.ndim != 1:
            raise ValueError(f"low {low.shape} and high {high.shape} must be 1-D of one shape.")
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(high > low)):
            raise ValueError(
                f"The Gaussian model needs a bounded action box with high > low; got "
                f"low={low.tolist()}, high={high.tolist()}."
            )
        if self.bounds not in BOUND_RULES:
            raise ValueError(f"bounds must be one of {BOUND_RULES}, got {self.bounds!r}.")
        if not 0.0 < self.floor < 1.0:
            raise ValueError(f"floor must lie in (0, 1), got {self.floor}.")
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)

    @property
    def centre(self) -> np.ndarray:
        """The centre ``c`` of the box."""
        return 0.5 * (self.low + self.high)

    @property
    def half_range(self) -> np.ndarray:
        """The half-range ``h`` of the box."""
        return 0.5 * (self.high - self.low)

    def to_model_space(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return ``y`` ``(N, A)`` and ``log |da/dy|`` ``(N,)`` of actions ``(N, A)``."""
        normalized = (np.asarray(actions, np.float64) - self.centre) / self.half_range
        log_scale = float(np.sum(np.log(self.half_range)))
        if self.bounds == "clip":
            return normalized, np.full(len(normalized), log_scale)
        inside = np.clip(normalized, -1.0 + SQUASH_EDGE, 1.0 - SQUASH_EDGE)
        return np.arctanh(inside), log_scale + np.log1p(-inside * inside).sum(axis=1)

    def to_actions(self, y: np.ndarray) -> np.ndarray:
        """Map model-space values ``(N, A)`` to actions in the box."""
        if self.bounds == "squash":
            y = np.tanh(y)
        return np.clip(self.centre + self.half_range * y, self.low, self.high)

    def transition_log_likelihoods(self, data: StackedDemos, params: GaussianParams) -> np.ndarray:
        """Return ``log pi(a_n|s_n)`` (a density on the box) of every transition, ``(N,)``."""
        y, log_jacobian = self.to_model_space(data.actions)
        return _gaussian_log_density(y - data.features @ params.mean_map, params.covariance) - (
            log_jacobian
        )

    def demo_scores(self, data: StackedDemos, params: GaussianParams) -> np.ndarray:
        """Every demonstration's average log-likelihood ``c_d``, shape ``(D,)``."""
        ll = self.transition_log_likelihoods(data, params)
        return data.per_demo(ll) / data.lengths

    def penalty(self, params: GaussianParams, l2: float) -> float:
        """``(l2 / 2) tr(W Σ⁻¹ Wᵀ)``, the ridge in the covariance's metric."""
        w = params.mean_map
        return 0.5 * l2 * float(np.sum(w * np.linalg.solve(params.covariance, w.T).T))

    def chance(self, data: StackedDemos) -> float:
        """``−Σ_j log(high_j − low_j)``: the uniform density over the action box."""
        return -float(np.sum(np.log(self.high - self.low)))

    def fit(
        self,
        data: StackedDemos,
        demo_weights: np.ndarray,
        l2: float,
        start: GaussianParams | None = None,
        *,
        tol: float = 0.0,
        max_iter: int = 0,
    ) -> InnerFit:
        """Solve the inner problem in closed form (``start``, ``tol``, ``max_iter`` are unused).

        Args:
            data: Stacked demonstrations with ``(N, A)`` actions.
            demo_weights: ``u_d >= 0`` per demonstration, not all zero;
                normalized here to sum to 1.
            l2: The ridge strength, positive (it also makes the normal
                equations solvable when the features are collinear).
            start: Ignored: there is nothing to warm-start.
            tol: Ignored.
            max_iter: Ignored.

        """
        per_step = np.asarray(demo_weights, np.float64) / data.lengths
        per_step = per_step / float(per_step @ data.lengths)
        v = per_step[data.demo]
        rows = np.flatnonzero(v > 0)
        phi, v = data.features[rows], v[rows]
        y, log_jacobian = self.to_model_space(data.actions[rows])
        weighted = phi * v[:, None]
        gram = phi.T @ weighted + l2 * np.eye(phi.shape[1])
        mean_map = np.linalg.solve(gram, weighted.T @ y)
        residuals = y - phi @ mean_map
        scatter = residuals.T @ (residuals * v[:, None]) + l2 * mean_map.T @ mean_map
        params = GaussianParams(mean_map, self.floored(scatter))
        ll = _gaussian_log_density(residuals, params.covariance) - log_jacobian
        value = -float(v @ ll) + self.penalty(params, l2)
        return InnerFit(params=params, value=value, iterations=0, converged=True, suboptimality=0.0)

    def floored(self, scatter: np.ndarray) -> np.ndarray:
        """Raise the eigenvalues of a symmetric ``scatter`` to ``floor²`` (the constrained ML)."""
        values, vectors = np.linalg.eigh(0.5 * (scatter + scatter.T))
        values = np.maximum(values, self.floor**2)
        return (vectors * values) @ vectors.T


def _gaussian_log_density(residuals: np.ndarray, covariance: np.ndarray) -> np.ndarray:
    """``log N(r; 0, Σ)`` of each row of ``residuals`` ``(N, A)``."""
    chol = np.linalg.cholesky(covariance)
    z = np.linalg.solve(chol, residuals.T)
    log_det = 2.0 * float(np.sum(np.log(np.diag(chol))))
    dims = residuals.shape[1]
    return -0.5 * (np.sum(z * z, axis=0) + log_det + dims * np.log(2.0 * np.pi))
