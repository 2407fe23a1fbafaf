"""Held-out (cross-fitted) likelihoods of whole demonstrations.

A demonstration's in-sample likelihood can be won by memorizing it: with
features local enough (one-hot cells, many random Fourier features), the
policy fitted to a random walk through states nobody else visits predicts
that walk's own actions, so it "beats chance". Here each demonstration is
scored by a policy it did not help fit: the demonstrations are split into
``K`` folds (whole demonstrations, seeded), and a demonstration of fold
``k`` is scored by the fit to the trusted demonstrations outside fold ``k``
(leave-one-demonstration-out when ``K`` is the number of demonstrations).
An untrusted demonstration is scored by the fit to all trusted ones, which
it did not enter either.

Two uses: choosing the feature map (:func:`heldout_log_likelihood`, the
held-out log-likelihood of the trusted demonstrations under each candidate
map) and the automatic trust rule of :mod:`rment_plugin.trust`.

How a demonstration's length enters a fit is the ``length`` rule:
``"average"`` is the paper's (every trusted demonstration weighs the same,
its steps share ``1 / T_d``), ``"total"`` weighs every trusted transition
the same (a short demonstration counts for its few steps only).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rment_plugin.data import StackedDemos
from rment_plugin.likelihood import InnerFit
from rment_plugin.model import MAX_ENT, PolicyModel

#: The length rules (see the module docstring).
LENGTH_RULES = ("average", "total")
#: The summaries of :func:`heldout_log_likelihood`.
STATISTICS = ("transitions", "demo-median")


@dataclass(frozen=True)
class FitSettings:
    """How the cross-fitted policies are fitted.

    Attributes:
        l2: L2 penalty of every fit.
        length: ``"average"`` or ``"total"`` (module docstring).
        folds: Number of folds ``K`` (at most the number of trusted
            demonstrations; fewer demonstrations mean leave-one-out).
        tol: L-BFGS tolerance.
        max_iter: Most L-BFGS iterations per fit.
        model: The policy model fitted (the discrete log-linear one by default).

    """

    l2: float = 1e-3
    length: str = "total"
    folds: int = 5
    tol: float = 1e-6
    max_iter: int = 500
    model: PolicyModel = MAX_ENT

    def __post_init__(self) -> None:
        if self.length not in LENGTH_RULES:
            raise ValueError(f"length must be one of {LENGTH_RULES}, got {self.length!r}.")


@dataclass
class Tally:
    """Inner fits and L-BFGS iterations spent, for the diagnostics (mutable, one per fit call)."""

    fits: int = 0
    iterations: int = 0


def demo_weights(data: StackedDemos, trusted: np.ndarray, length: str) -> np.ndarray:
    """Return the inner problem's demonstration weights ``u_d`` (summing to 1) of a trusted set."""
    mass = trusted.astype(np.float64)
    if length == "total":
        mass = mass * data.lengths
    return mass / mass.sum()


def fit_policy(
    data: StackedDemos,
    trusted: np.ndarray,
    settings: FitSettings,
    start: np.ndarray | None = None,
    tally: Tally | None = None,
) -> InnerFit:
    """Fit the log-linear policy to the ``trusted`` demonstrations (a boolean mask ``(D,)``)."""
    fit = settings.model.fit(
        data,
        demo_weights(data, trusted, settings.length),
        settings.l2,
        start,
        tol=settings.tol,
        max_iter=settings.max_iter,
    )
    if tally is not None:
        tally.fits += 1
        tally.iterations += fit.iterations
    return fit


def fold_of(n_demos: int, n_folds: int, seed: int) -> np.ndarray:
    """Assign each of ``n_demos`` demonstrations to one of ``n_folds`` folds, seeded, balanced."""
    order = np.random.default_rng(seed).permutation(n_demos)
    folds = np.empty(n_demos, dtype=np.int64)
    folds[order] = np.arange(n_demos) % max(1, n_folds)
    return folds


def trusted_folds(trusted: np.ndarray, n_folds: int, seed: int) -> list[np.ndarray]:
    """The held-out folds of the trusted demonstrations, as masks ``(D,)``.

    Empty when fewer than 2 folds are possible (a single trusted
    demonstration: nothing else to learn from).

    Raises:
        ValueError: No demonstration is trusted.

    """
    members = np.flatnonzero(trusted)
    if len(members) == 0:
        raise ValueError("At least one demonstration must be trusted.")
    n_folds = min(n_folds, len(members))
    if n_folds < 2:
        return []
    folds = np.full(len(trusted), -1)
    folds[members] = fold_of(len(members), n_folds, seed)
    return [folds == k for k in range(n_folds)]


@dataclass(frozen=True)
class HeldOut:
    """Held-out log-likelihoods of every demonstration.

    Attributes:
        totals: ``Σ_t log pi(a_t|s_t)`` of each demonstration under a fit it
            did not enter, shape ``(D,)``.
        full: The fit to all trusted demonstrations (it scores the untrusted).

    """

    totals: np.ndarray
    full: InnerFit


def heldout(
    data: StackedDemos,
    trusted: np.ndarray,
    settings: FitSettings,
    *,
    seed: int,
    tally: Tally | None = None,
    full: InnerFit | None = None,
) -> HeldOut:
    """Score every demonstration by a fit to trusted demonstrations outside its fold.

    Args:
        data: The stacked demonstrations.
        trusted: Boolean mask ``(D,)`` of the demonstrations the policy may learn from.
        settings: Fit settings (folds, L2, length rule).
        seed: Seed of the fold assignment.
        tally: Counts the fits, when given.
        full: The fit to all trusted demonstrations when the caller has it
            (it is fitted otherwise).

    Raises:
        ValueError: No demonstration is trusted.

    """
    trusted = np.asarray(trusted, dtype=bool)
    folds = trusted_folds(trusted, settings.folds, seed)
    if full is None:
        full = fit_policy(data, trusted, settings, tally=tally)
    ll = settings.model.transition_log_likelihoods(data, full.params)
    for held in folds:
        fit = fit_policy(data, trusted & ~held, settings, start=full.params, tally=tally)
        rows = held[data.demo]
        ll[rows] = settings.model.transition_log_likelihoods(data, fit.params)[rows]
    if not folds:  # a single trusted demonstration: scored at chance
        ll[trusted[data.demo]] = settings.model.chance(data)
    totals = data.per_demo(ll)
    return HeldOut(totals=totals, full=full)


def heldout_log_likelihood(
    data: StackedDemos,
    trusted: np.ndarray,
    settings: FitSettings,
    *,
    seed: int,
    statistic: str = "transitions",
) -> float:
    """A feature map's score: the held-out log-likelihood of the trusted demonstrations.

    ``statistic`` says how the held-out log-likelihoods are summarized:
    ``"transitions"``, their total per trusted transition, or
    ``"demo-median"``, the median over the trusted demonstrations of each
    one's average per step (one demonstration in states the others never
    reached cannot decide it). Only the trusted demonstrations are scored, so
    no fit to all of them is needed; each fold's fit starts from the previous
    fold's (both estimate the same policy), which converges in fewer
    iterations than a start from zeros. A single trusted demonstration is
    scored at chance, as :func:`heldout` scores it.

    Raises:
        ValueError: ``statistic`` is not one of :data:`STATISTICS`.

    """
    if statistic not in STATISTICS:
        raise ValueError(f"statistic must be one of {STATISTICS}, got {statistic!r}.")
    trusted = np.asarray(trusted, dtype=bool)
    folds = trusted_folds(trusted, settings.folds, seed)
    if not folds:
        return float(settings.model.chance(data))
    held_ll = np.zeros(len(data.actions))
    total, start = 0.0, None
    for held in folds:
        fit = fit_policy(data, trusted & ~held, settings, start=start)
        start = fit.params
        rows = held[data.demo]
        ll = settings.model.transition_log_likelihoods(data, fit.params)
        total += float(ll[rows].sum())
        held_ll[rows] = ll[rows]
    if statistic == "transitions":
        return total / float(data.lengths[trusted].sum())
    return float(np.median(data.per_demo(held_ll)[trusted] / data.lengths[trusted]))
