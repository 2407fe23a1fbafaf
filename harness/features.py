"""State feature maps for linear learners.

A feature map turns a batch of observations into state features
``phi(s)`` of shape ``(N, n_features)``. Linear learners over discrete actions
cross them with a one-hot action, ``f(s, a) = phi(s) ⊗ e_a``, so a log-linear
policy is ``pi(a|s) ∝ exp(phi(s) · Λ[:, a])`` with ``Λ`` of shape
``(n_features, n_actions)``.

Maps are frozen dataclasses: :meth:`FeatureMap.fit` returns a fitted copy
(standardization statistics, RBF centres, Fourier frequencies) and never
changes the receiver, so one default map can serve many fits.
"""

from __future__ import annotations

import abc
import dataclasses
from dataclasses import dataclass, field

import numpy as np


class FeatureMap(abc.ABC):
    """Maps observations to state features ``(N, n_features)``."""

    @abc.abstractmethod
    def fit(self, observations: np.ndarray) -> FeatureMap:
        """Return a copy fitted to ``observations`` of shape ``(N, *obs_shape)``."""

    @abc.abstractmethod
    def transform(self, observations: np.ndarray) -> np.ndarray:
        """Return the features of ``observations``, shape ``(N, n_features)``, float64."""

    @property
    @abc.abstractmethod
    def n_features(self) -> int:
        """Number of state features (only defined once fitted for data-driven maps)."""

    def coarsened(self) -> FeatureMap:
        """Return an unfitted, smoother map of the same family (default: this map).

        Learners that judge demonstrations (RM-ENT's choice of weights) use it:
        a policy over very local features can fit a wrong demonstration in the
        states only it visits, while a smoother one must agree with the others.
        """
        return self

    def widened(self, factor: float) -> FeatureMap:
        """Return an unfitted map of the same family whose kernels are ``factor`` times wider.

        A map without a kernel length (one-hot cells, the linear map) returns
        itself. Learners that imitate in closed loop use it: a wider kernel
        extrapolates to the states the demonstrations did not visit instead
        of falling back to the constant there.
        """
        return self

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        """Return the features of ``observations`` (see :meth:`transform`)."""
        return self.transform(observations)


def _require_fitted(value: np.ndarray | None, owner: str) -> np.ndarray:
    if value is None:
        raise RuntimeError(f"{owner} is not fitted: call .fit(observations) first.")
    return value


@dataclass(frozen=True)
class OneHotFeatures(FeatureMap):
    """One-hot encoding of a discrete observation (a grid cell index).

    Attributes:
        n_states: Number of discrete observations.

    """

    n_states: int

    def fit(self, observations: np.ndarray) -> OneHotFeatures:
        """Nothing to fit; returns ``self``."""
        return self

    def transform(self, observations: np.ndarray) -> np.ndarray:
        """Return one-hot rows, shape ``(N, n_states)``."""
        idx = np.asarray(observations).reshape(-1).astype(np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= self.n_states):
            raise ValueError(
                f"Observations must lie in [0, {self.n_states}), got {idx.min()}..{idx.max()}."
            )
        out = np.zeros((idx.size, self.n_states))
        out[np.arange(idx.size), idx] = 1.0
        return out

    @property
    def n_features(self) -> int:
        """Number of states."""
        return self.n_states


@dataclass(frozen=True)
class _Standardizer:
    mean: np.ndarray
    std: np.ndarray

    @staticmethod
    def fit(observations: np.ndarray) -> _Standardizer:
        x = np.asarray(observations, dtype=np.float64).reshape(len(observations), -1)
        std = x.std(axis=0)
        # Constant dimensions would divide by zero; leave them unscaled.
        std = np.where(std < 1e-8, 1.0, std)
        return _Standardizer(x.mean(axis=0), std)

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        x = np.asarray(observations, dtype=np.float64).reshape(len(observations), -1)
        return (x - self.mean) / self.std


@dataclass(frozen=True)
class RBFFeatures(FeatureMap):
    """Gaussian radial basis functions on a regular grid over standardized states.

    Suited to low-dimensional states (MountainCar's two). The grid spans the
    range of the fitted observations in each dimension. The default 15 x 15
    grid is what a linear max-ent policy needs to match MountainCar's expert
    (normalized return about 1.0, against 0.89 to 0.96 with 10 x 10 centres).

    Attributes:
        per_dim: Number of centres along each state dimension.
        width: Gaussian width as a multiple of the grid spacing.
        bias: Whether to append a constant feature.

    """

    per_dim: int = 15
    width: float = 1.0
    bias: bool = True
    _scale: _Standardizer | None = field(default=None, repr=False, compare=False)
    _centres: np.ndarray | None = field(default=None, repr=False, compare=False)
    _sigma: np.ndarray | None = field(default=None, repr=False, compare=False)

    def fit(self, observations: np.ndarray) -> RBFFeatures:
        """Fit the standardization and place the centres on the data's range."""
        scale = _Standardizer.fit(observations)
        z = scale(observations)
        lo, hi = z.min(axis=0), z.max(axis=0)
        axes = [np.linspace(a, b, self.per_dim) for a, b in zip(lo, hi, strict=True)]
        centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, z.shape[1])
        spacing = np.maximum((hi - lo) / max(self.per_dim - 1, 1), 1e-3)
        return dataclasses.replace(
            self, _scale=scale, _centres=centres, _sigma=self.width * spacing
        )

    def transform(self, observations: np.ndarray) -> np.ndarray:
        """Return RBF activations (and the bias), shape ``(N, n_features)``."""
        centres = _require_fitted(self._centres, "RBFFeatures")
        # Squared scaled distances as |z|² − 2 z·c + |c|²: one matrix product
        # instead of an (N, centres, dim) temporary.
        z = self._scale(observations) / self._sigma  # type: ignore[misc]
        c = centres / self._sigma
        d2 = (z * z).sum(axis=1)[:, None] - 2.0 * (z @ c.T) + (c * c).sum(axis=1)[None, :]
        phi = np.exp(-0.5 * np.maximum(d2, 0.0))
        if self.bias:
            phi = np.concatenate([phi, np.ones((len(phi), 1))], axis=1)
        return phi

    def coarsened(self) -> RBFFeatures:
        """Half the centres per dimension, each 1.5x as wide relative to the spacing."""
        return RBFFeatures(
            per_dim=max(2, self.per_dim // 2), width=1.5 * self.width, bias=self.bias
        )

    def widened(self, factor: float) -> RBFFeatures:
        """The same centres, each ``factor`` times as wide."""
        return RBFFeatures(per_dim=self.per_dim, width=factor * self.width, bias=self.bias)

    @property
    def n_features(self) -> int:
        """Number of centres (plus one for the bias)."""
        return len(_require_fitted(self._centres, "RBFFeatures")) + int(self.bias)


@dataclass(frozen=True)
class FourierFeatures(FeatureMap):
    """Random Fourier features of standardized states (an RBF-kernel approximation).

    ``phi(s) = sqrt(2 / K) cos(W z + b)`` with ``W ~ N(0, 1 / bandwidth²)`` and
    ``b ~ U[0, 2π)``, drawn from ``seed`` so a map is reproducible.

    Attributes:
        n_components: Number of random features K.
        bandwidth: Kernel length scale in standardized units.
        seed: Seed of the random frequencies and phases.
        bias: Whether to append a constant feature.

    """

    n_components: int = 200
    bandwidth: float = 1.0
    seed: int = 0
    bias: bool = True
    _scale: _Standardizer | None = field(default=None, repr=False, compare=False)
    _freqs: np.ndarray | None = field(default=None, repr=False, compare=False)
    _phases: np.ndarray | None = field(default=None, repr=False, compare=False)

    def fit(self, observations: np.ndarray) -> FourierFeatures:
        """Fit the standardization and draw the frequencies."""
        scale = _Standardizer.fit(observations)
        dim = scale.mean.shape[0]
        rng = np.random.default_rng(self.seed)
        freqs = rng.normal(0.0, 1.0 / self.bandwidth, size=(dim, self.n_components))
        phases = rng.uniform(0.0, 2 * np.pi, size=self.n_components)
        return dataclasses.replace(self, _scale=scale, _freqs=freqs, _phases=phases)

    def widened(self, factor: float) -> FourierFeatures:
        """The same draws with a ``factor`` times longer length scale (frequencies / factor)."""
        return FourierFeatures(
            n_components=self.n_components,
            bandwidth=factor * self.bandwidth,
            seed=self.seed,
            bias=self.bias,
        )

    def transform(self, observations: np.ndarray) -> np.ndarray:
        """Return the random features (and the bias), shape ``(N, n_features)``."""
        freqs = _require_fitted(self._freqs, "FourierFeatures")
        z = self._scale(observations)  # type: ignore[misc]
        phi = np.sqrt(2.0 / self.n_components) * np.cos(z @ freqs + self._phases)
        if self.bias:
            phi = np.concatenate([phi, np.ones((len(phi), 1))], axis=1)
        return phi

    @property
    def n_features(self) -> int:
        """Number of random features (plus one for the bias)."""
        return self.n_components + int(self.bias)


@dataclass(frozen=True)
class LinearFeatures(FeatureMap):
    """The standardized raw observation, flattened, with a constant feature.

    A log-linear policy over it is a plain multinomial logistic regression on
    the observation (R-PIL's expert model). Its few parameters generalize
    across states instead of memorizing them; it imitates experts whose
    action boundaries are roughly linear in the state (LunarLander, CartPole).

    Attributes:
        bias: Whether to append a constant feature.

    """

    bias: bool = True
    _scale: _Standardizer | None = field(default=None, repr=False, compare=False)

    def fit(self, observations: np.ndarray) -> LinearFeatures:
        """Fit the standardization."""
        return dataclasses.replace(self, _scale=_Standardizer.fit(observations))

    def transform(self, observations: np.ndarray) -> np.ndarray:
        """Return the standardized observation (and the bias), shape ``(N, n_features)``."""
        scale = _require_fitted(self._scale, "LinearFeatures")
        z = scale(observations)
        if self.bias:
            z = np.concatenate([z, np.ones((len(z), 1))], axis=1)
        return z

    @property
    def n_features(self) -> int:
        """Observation dimensions (plus one for the bias)."""
        return len(_require_fitted(self._scale, "LinearFeatures").mean) + int(self.bias)


@dataclass(frozen=True)
class WithBias(FeatureMap):
    """Another map's features with a constant feature appended.

    Over one-hot cells a log-linear policy without a constant has no opinion
    in a cell no demonstration visited (uniform there); with it, the
    constant's weights are the policy shared by every cell, and the L2
    penalty leaves the per-cell weights near zero where there is no data, so
    an unvisited cell is predicted by what the demonstrations do elsewhere.

    Attributes:
        inner: The map whose features come first (unfitted or fitted).

    """

    inner: FeatureMap

    def fit(self, observations: np.ndarray) -> WithBias:
        """Fit the inner map (returns ``self`` when the inner map has nothing to fit)."""
        fitted = self.inner.fit(observations)
        return self if fitted is self.inner else WithBias(fitted)

    def transform(self, observations: np.ndarray) -> np.ndarray:
        """Return the inner features and a column of ones, shape ``(N, n_features)``."""
        z = self.inner.transform(observations)
        return np.concatenate([z, np.ones((len(z), 1))], axis=1)

    @property
    def n_features(self) -> int:
        """The inner map's features plus one."""
        return self.inner.n_features + 1

    def coarsened(self) -> FeatureMap:
        """The inner map's coarsened map, with the constant."""
        coarse = self.inner.coarsened()
        return self if coarse is self.inner else WithBias(coarse)

    def widened(self, factor: float) -> FeatureMap:
        """The inner map's widened map, with the constant."""
        wide = self.inner.widened(factor)
        return self if wide is self.inner else WithBias(wide)
