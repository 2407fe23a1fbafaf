"""The outer search of RM-ENT over demonstration weights.

The paper's final problem (Appendix B) is

    min_{Λ, w}  −(1/M) Σ_d w_d c_d(Λ) + (l2 / 2) ||Λ||²
    s.t.        Σ_d w_d = M,  0 <= w_d <= 1,

non-convex jointly but easy in each block:

* for fixed ``w`` it is the convex weighted max-ent fit of
  :mod:`rment_plugin.likelihood`;
* for fixed ``Λ`` it is a linear program over the capped simplex, solved by
  putting weight 1 on the ``floor(M)`` demonstrations with the largest
  ``c_d`` and the remainder ``M − floor(M)`` on the next one (the *top-M step*).

Block-coordinate descent (alternation) never increases the objective and
stops in a few rounds, but may stop in a local optimum, so it is run from
several starting points: the pooled fit of all demonstrations and fits of
single demonstrations (a clean demonstration's own fit already ranks the
other clean ones first). A single-demonstration start is first followed with
cheap, loose inner fits; it is continued with exact fits only unless its end
point is provably worse than the best found so far (a loose fit's value minus
its suboptimality bound is a lower bound on the exact value). Because the LP's
optimum is a vertex of the capped simplex for every ``Λ``, the global optimum
is the best inner fit over all vertices; when there are at most
``exact_limit`` of them the search enumerates them all and is exact.

The alternation's fixed points need not be *swap-optimal* for an integer
``M``: exchanging one trusted demonstration for an untrusted one and
refitting can lower the objective although no single top-M step proposes it
(the ranking under the current ``Λ`` changes only after the refit). So the
best end point is followed by an exchange pass (:meth:`Search._exchange`):
every one-swap neighbour is tried, each screened first with a loose fit
whose lower bound must beat the incumbent, and the first improving swap is
taken and the alternation resumed, until no swap improves. The returned
point is then optimal against every vertex one swap away.

The search is written against a :class:`WeightStep` so that the automatic
choice of ``M`` (:mod:`rment_plugin.auto_m`) reuses it with a different
``w``-step, and against a :class:`~rment_plugin.model.PolicyModel` so that
the same search fits the discrete log-linear policy (the default) or the
Gaussian policy of ``Box`` actions (:mod:`rment_plugin.gaussian`, whose
inner fits are closed form and exact). Inner fits are cached per weight
vector: different starts that reach the same subset cost one fit.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from threadpoolctl import threadpool_limits

from rment_plugin.data import StackedDemos
from rment_plugin.likelihood import InnerFit
from rment_plugin.model import MAX_ENT, PolicyModel

#: BLAS threads while searching (see :meth:`Search.run`).
BLAS_THREADS = 1
#: L-BFGS tolerance and iteration budget of the loose fits that screen starts.
LOOSE_TOL = 1e-4
LOOSE_MAX_ITER = 30


@dataclass(frozen=True)
class SearchSettings:
    """Numerical settings of the search.

    Attributes:
        l2: L2 penalty of the inner problem.
        tol: L-BFGS tolerance (relative decrease and gradient).
        max_iter: Most L-BFGS iterations per inner fit.
        max_rounds: Most alternation rounds per start.
        restarts: Most single-demonstration starts (all demonstrations when
            there are no more than this; otherwise a seeded random sample).
        exact_limit: Enumerate every vertex when there are at most this many.

    """

    l2: float = 1e-5
    tol: float = 1e-8
    max_iter: int = 1000
    max_rounds: int = 50
    restarts: int = 20
    exact_limit: int = 512


class WeightStep(Protocol):
    """The ``w``-block of the problem: its feasible vertices and its exact minimizer."""

    def select(self, scores: np.ndarray, params: Any) -> np.ndarray:
        """Return the optimal weights ``(D,)`` for fixed ``Λ`` given the scores ``c_d(Λ)``."""
        ...

    def objective(self, weights: np.ndarray, fit: InnerFit) -> float:
        """Return the outer objective of ``weights`` with their inner fit."""
        ...

    def pooled(self, n_demos: int) -> np.ndarray:
        """Return the weights of the pooled start (every demonstration alike)."""
        ...

    def n_vertices(self, n_demos: int) -> int:
        """Return how many vertices the feasible set has."""
        ...

    def vertices(self, n_demos: int) -> Iterator[np.ndarray]:
        """Yield every vertex of the feasible set, in a deterministic order."""
        ...

    def neighbours(self, weights: np.ndarray) -> list[np.ndarray]:
        """Return vertices next to ``weights`` that the alternation alone cannot reach."""
        ...

    def swaps(self, weights: np.ndarray, scores: np.ndarray) -> Iterator[np.ndarray]:
        """Yield the vertices one exchange away from ``weights``, likeliest improvements first."""
        ...


@dataclass(frozen=True)
class TopM:
    """The paper's ``w``-step: ``Σ w_d = M``, ``0 <= w_d <= 1``.

    Attributes:
        m: The trusted mass ``M``, ``0 < M <= D``; need not be an integer.

    """

    m: float

    def select(self, scores: np.ndarray, params: Any) -> np.ndarray:
        """Weight 1 on the ``floor(M)`` best scores and the remainder on the next one."""
        order = np.argsort(-scores, kind="stable")
        whole = math.floor(self.m + 1e-12)
        weights = np.zeros(len(scores))
        weights[order[:whole]] = 1.0
        if whole < len(scores) and self.m - whole > 1e-12:
            weights[order[whole]] = self.m - whole
        return weights

    def objective(self, weights: np.ndarray, fit: InnerFit) -> float:
        """Return the inner value: it is the paper's objective (weights enter as ``w_d / M``)."""
        return fit.value

    def pooled(self, n_demos: int) -> np.ndarray:
        """Uniform weights ``M / D``."""
        return np.full(n_demos, self.m / n_demos)

    def n_vertices(self, n_demos: int) -> int:
        """``C(D, M)``, or ``C(D, floor M) (D − floor M)`` for a fractional ``M``."""
        whole = math.floor(self.m + 1e-12)
        if self.m - whole <= 1e-12:
            return math.comb(n_demos, whole)
        return math.comb(n_demos, whole) * (n_demos - whole)

    def neighbours(self, weights: np.ndarray) -> list[np.ndarray]:
        """For a fractional ``M``: the vertices that move the fraction to another demonstration.

        The fraction either swaps with a whole weight or moves to a zero one
        (``D − 1`` moves, each an edge of the capped simplex). For fixed ``Λ``
        the top-M step puts it on the ``(floor(M) + 1)``-th best score, but
        after refitting ``Λ`` another place can be better, a move the top-M step
        never proposes. An integer ``M`` has no such moves.
        """
        fractional = np.flatnonzero((weights > 0) & (weights < 1))
        if len(fractional) == 0:
            return []
        j = fractional[0]
        moves = []
        for other in np.flatnonzero(np.arange(len(weights)) != j):
            moved = weights.copy()
            moved[other], moved[j] = weights[j], weights[other]
            moves.append(moved)
        return moves

    def swaps(self, weights: np.ndarray, scores: np.ndarray) -> Iterator[np.ndarray]:
        """Exchange one whole weight with one zero weight (integer or fractional ``M``).

        Ordered so that the likeliest improvements come first: the worst-scored
        trusted demonstration against the best-scored untrusted one.
        """
        trusted = np.flatnonzero(weights >= 1.0 - 1e-12)
        dropped = np.flatnonzero(weights <= 1e-12)
        trusted = trusted[np.argsort(scores[trusted], kind="stable")]
        dropped = dropped[np.argsort(-scores[dropped], kind="stable")]
        for i in trusted:
            for j in dropped:
                swapped = weights.copy()
                swapped[i], swapped[j] = 0.0, 1.0
                yield swapped

    def vertices(self, n_demos: int) -> Iterator[np.ndarray]:
        """Every ``floor(M)``-subset, times every position of the fractional weight."""
        whole = math.floor(self.m + 1e-12)
        fraction = self.m - whole
        for subset in itertools.combinations(range(n_demos), whole):
            weights = np.zeros(n_demos)
            weights[list(subset)] = 1.0
            if fraction <= 1e-12:
                yield weights
                continue
            for extra in sorted(set(range(n_demos)) - set(subset)):
                vertex = weights.copy()
                vertex[extra] = fraction
                yield vertex


@dataclass(frozen=True)
class Solution:
    """The best point the search found.

    Attributes:
        weights: ``w_d`` in ``[0, 1]``, shape ``(D,)``.
        params: The policy parameters: ``Λ`` of shape ``(K, A)`` for the
            discrete model, the model's own parameters otherwise.
        scores: ``c_d(Λ)`` of every demonstration, shape ``(D,)``.
        objective: The outer objective at (``Λ``, ``w``).
        method: ``"enumeration"`` (exact) or ``"alternation"`` (multi-start).
        starts: Starting points the alternation was run from (0 when enumerating).
        screened_out: Starts dropped after screening, their end point provably
            worse than the best.
        rounds: Alternation rounds over all starts.
        inner_fits: Inner problems solved (exact and loose).
        iterations: L-BFGS iterations over all inner fits.
        unconverged: Exact inner fits that stopped before meeting the tolerance.
        swaps: Improving exchanges the exchange pass made (0 when enumerating).
        groups: Sizes of the end points reached from the other coherent groups
            of the dropped demonstrations (:func:`rment_plugin.auto_m.solve_auto`),
            empty when none was sought.

    """

    weights: np.ndarray
    params: Any
    scores: np.ndarray
    objective: float
    method: str
    starts: int
    screened_out: int
    rounds: int
    inner_fits: int
    iterations: int
    unconverged: int
    swaps: int = 0
    groups: tuple[int, ...] = ()

    @property
    def mass(self) -> float:
        """``M = Σ w_d``."""
        return float(self.weights.sum())


class Search:
    """Multi-start alternation or exact enumeration for one ``w``-step.

    Args:
        data: The stacked demonstrations.
        step: The ``w``-block.
        settings: Numerical settings.
        seed: Seed of the choice of single-demonstration starts.
        model: The policy model fitted for each weight vector.

    """

    def __init__(
        self,
        data: StackedDemos,
        step: WeightStep,
        settings: SearchSettings,
        seed: int,
        model: PolicyModel = MAX_ENT,
    ) -> None:
        self.data, self.step, self.settings, self.model = data, step, settings, model
        self._rng = np.random.default_rng(seed)
        self._cache: dict[bytes, InnerFit] = {}
        self._loose_cache: dict[bytes, InnerFit] = {}
        self._screened_out = 0
        self._iterations = 0
        self._unconverged = 0
        self._rounds = 0
        self._swaps = 0

    def fit(self, weights: np.ndarray, start: np.ndarray | None) -> InnerFit:
        """Solve (or recall) the inner problem of ``weights``, normalized to ``w / Σ w``."""
        return self._solve(self._cache, weights, start, self.settings.tol, self.settings.max_iter)

    def loose_fit(self, weights: np.ndarray, start: np.ndarray | None) -> InnerFit:
        """Fit (or recall) ``weights`` loosely, for screening a start.

        Screening needs rankings, not digits, and a single demonstration's fit
        with a small L2 converges slowly (it nearly separates), so these fits
        get a looser tolerance, a short iteration budget and a cache of their own.
        """
        return self._solve(self._loose_cache, weights, start, LOOSE_TOL, LOOSE_MAX_ITER)

    def _solve(
        self,
        cache: dict[bytes, InnerFit],
        weights: np.ndarray,
        start: np.ndarray | None,
        tol: float,
        max_iter: int,
    ) -> InnerFit:
        normalized = weights / weights.sum()
        key = np.round(normalized, 12).tobytes()
        cached = cache.get(key)
        if cached is None:
            cached = self.model.fit(
                self.data, normalized, self.settings.l2, start, tol=tol, max_iter=max_iter
            )
            cache[key] = cached
            self._iterations += cached.iterations
            if cache is self._cache:
                self._unconverged += int(not cached.converged)
        return cached

    def run(self) -> Solution:
        """Enumerate when the vertices are few enough, otherwise alternate from every start.

        BLAS runs single-threaded meanwhile: the products here are small and
        many, and on a busy machine (a sweep runs one job per core) extra BLAS
        threads only contend; measured on 2 busy cores, they made one
        MountainCar fit 6x slower and L-BFGS-B's own vector steps 250x slower.
        """
        with threadpool_limits(limits=BLAS_THREADS, user_api="blas"):
            if self.step.n_vertices(self.data.n_demos) <= self.settings.exact_limit:
                return self._enumerate()
            return self._alternate_from_starts()

    def resume(self, weights: np.ndarray) -> Solution:
        """Alternate from ``weights`` with exact fits, as from one start of the search."""
        with threadpool_limits(limits=BLAS_THREADS, user_api="blas"):
            fit = self.fit(weights, None)
            return self._solution(
                self._alternate(weights, fit.params), method="alternation", starts=1
            )

    def _enumerate(self) -> Solution:
        best: tuple[float, np.ndarray, InnerFit] | None = None
        warm = None
        for vertex in self.step.vertices(self.data.n_demos):
            fit = self.fit(vertex, warm)
            warm = fit.params
            value = self.step.objective(vertex, fit)
            if best is None or value < best[0] - 1e-12:
                best = (value, vertex, fit)
        assert best is not None  # a feasible set always has a vertex
        return self._solution(best, method="enumeration", starts=0)

    def _starts(self) -> list[np.ndarray]:
        """Weights whose inner fits seed the alternation: pooled, then single demonstrations."""
        n = self.data.n_demos
        singles = np.arange(n)
        if n > self.settings.restarts:
            singles = np.sort(self._rng.choice(n, size=self.settings.restarts, replace=False))
        starts = [self.step.pooled(n)]
        for d in singles:
            single = np.zeros(n)
            single[d] = 1.0
            starts.append(single)
        return starts

    def _alternate_from_starts(self) -> Solution:
        pooled, *singles = self._starts()
        # The pooled problem is the all-demonstrations vertex's (weights are
        # normalized), so it is solved exactly and cached.
        pooled_fit = self.fit(pooled, None)
        best = self._alternate(self._select(pooled_fit), pooled_fit.params)
        for single in singles:
            weights, loose = self._screen(
                self.loose_fit(single, pooled_fit.params), pooled_fit.params
            )
            lower_bound = dataclasses.replace(loose, value=loose.value - loose.suboptimality)
            if self.step.objective(weights, lower_bound) > best[0]:
                self._screened_out += 1
                continue
            candidate = self._alternate(weights, loose.params)
            if candidate[0] < best[0] - 1e-12:
                best = candidate
        best = self._exchange(best)
        return self._solution(best, method="alternation", starts=1 + len(singles))

    def _exchange(
        self, best: tuple[float, np.ndarray, InnerFit]
    ) -> tuple[float, np.ndarray, InnerFit]:
        """Take improving one-swap moves (then resume alternating) until none improves.

        A swap is fitted exactly only when a loose fit's lower bound (its value
        minus its suboptimality bound) is below the incumbent's value; the
        bound is exact, so skipping cannot miss an improving swap.
        """
        improved = True
        while improved:
            improved = False
            value, weights, fit = best
            scores = self.model.demo_scores(self.data, fit.params)
            for swapped in self.step.swaps(weights, scores):
                loose = self.loose_fit(swapped, fit.params)
                lower_bound = dataclasses.replace(loose, value=loose.value - loose.suboptimality)
                if self.step.objective(swapped, lower_bound) >= value - 1e-12:
                    continue
                exact = self.fit(swapped, loose.params)
                if self.step.objective(swapped, exact) < value - 1e-12:
                    self._swaps += 1
                    best = self._alternate(swapped, exact.params)
                    improved = True
                    break
        return best

    def _select(self, fit: InnerFit) -> np.ndarray:
        return self.step.select(self.model.demo_scores(self.data, fit.params), fit.params)

    def _screen(self, fit: InnerFit, warm: np.ndarray) -> tuple[np.ndarray, InnerFit]:
        """Alternate with loose fits, warm-started from ``warm``, until the weights repeat."""
        weights = self._select(fit)
        for _ in range(self.settings.max_rounds):
            fit = self.loose_fit(weights, warm)
            proposal = self._select(fit)
            if np.array_equal(proposal, weights):
                break
            weights = proposal
        return weights, fit

    def _alternate(
        self, weights: np.ndarray, start: np.ndarray
    ) -> tuple[float, np.ndarray, InnerFit]:
        """Alternate exact inner fits and ``w``-steps from ``weights``, then try neighbours.

        Stops when ``w`` repeats or stops improving and no neighbour is better.
        """
        fit = self.fit(weights, start)
        value = self.step.objective(weights, fit)
        for _ in range(self.settings.max_rounds):
            self._rounds += 1
            proposal = self._select(fit)
            if np.array_equal(proposal, weights):
                proposal, proposal_fit, proposal_value = self._best_neighbour(weights, fit)
            else:
                proposal_fit = self.fit(proposal, fit.params)
                proposal_value = self.step.objective(proposal, proposal_fit)
            # Exact block steps cannot increase the objective; stop on a tie so
            # that two equally good subsets cannot cycle.
            if proposal_value >= value - 1e-12:
                break
            weights, fit, value = proposal, proposal_fit, proposal_value
        return value, weights, fit

    def _best_neighbour(
        self, weights: np.ndarray, fit: InnerFit
    ) -> tuple[np.ndarray, InnerFit, float]:
        best = (weights, fit, self.step.objective(weights, fit))
        for neighbour in self.step.neighbours(weights):
            neighbour_fit = self.fit(neighbour, fit.params)
            value = self.step.objective(neighbour, neighbour_fit)
            if value < best[2]:
                best = (neighbour, neighbour_fit, value)
        return best

    def _solution(
        self, best: tuple[float, np.ndarray, InnerFit], *, method: str, starts: int
    ) -> Solution:
        value, weights, fit = best
        return Solution(
            weights=weights,
            params=fit.params,
            scores=self.model.demo_scores(self.data, fit.params),
            objective=float(value),
            method=method,
            starts=starts,
            screened_out=self._screened_out,
            rounds=self._rounds,
            inner_fits=len(self._cache) + len(self._loose_cache),
            iterations=self._iterations,
            unconverged=self._unconverged,
            swaps=self._swaps,
        )


def solve_top_m(
    data: StackedDemos,
    m: float,
    settings: SearchSettings,
    *,
    seed: int = 0,
    model: PolicyModel = MAX_ENT,
) -> Solution:
    """Solve the paper's problem for a given trusted mass ``M``.

    Args:
        data: The stacked demonstrations.
        m: ``M``, with ``0 < M <= D``.
        settings: Numerical settings.
        seed: Seed of the choice of starts.
        model: The policy model (the discrete log-linear one by default).

    Raises:
        ValueError: ``M`` is outside ``(0, D]``.

    """
    if not 0 < m <= data.n_demos + 1e-12:
        raise ValueError(
            f"M must lie in (0, {data.n_demos}] for {data.n_demos} demonstrations, got {m}."
        )
    step = TopM(min(float(m), float(data.n_demos)))
    return Search(data, step, settings, seed, model).run()
