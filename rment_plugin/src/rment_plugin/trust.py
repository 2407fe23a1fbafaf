"""The cross-fitted automatic trust rule of RM-ENT (``M = "auto"``, ``trust = "crossfit"``).

Two assumptions, both stated to the user:

1. A demonstration worth trusting is predicted better than chance by a
   policy learned from the *other* trusted demonstrations. Random-policy
   rollouts and random labels fail this test whatever their number: under a
   policy fitted to data that holds any expert signal, uniformly random
   actions score ``−log |A| − KL(U ‖ pi) < −log |A|`` per step in
   expectation. Because the policy never saw the demonstration it scores
   (:mod:`rment_plugin.crossfit`), the test cannot be passed by memorizing
   states only that demonstration visits.
2. The expert's demonstrations are the largest *coherent group*: the trusted
   demonstrations may hold a second self-consistent policy (action-flipped
   labels, a permuted expert rolled out in the environment) that also beats
   chance, because its demonstrations vouch for each other held out. Such a
   group is found as a two-component mixture of log-linear policies over
   whole demonstrations (hard EM: each demonstration goes to the policy that
   explains its actions better, each policy is refitted to its members).
   Two tests, and a split is accepted when either finds more than
   ``split_evidence`` nats per step of evidence on the smaller group
   (``split_test = "either"``, the default): the larger group's policy
   predicts the smaller group's actions *worse than chance* (the groups
   contradict each other; the smaller group never entered that fit, so the
   test is held out by construction), or the two-group model explains the
   trusted demonstrations better held out than the pooled policy (and in
   total). Then the larger group (by number of demonstrations) is kept.
   The EM is started from the ``split_starts`` demonstrations the pooled
   policy explains worst per step, in turn, until a split is accepted.
   Measured on the development seeds, each test misses a case the other
   finds: a few short wrong rollouts predict each other held out worse than
   the pooled policy does (LunarLander's structured adversary), and a wrong
   policy in states where the expert's policy is unsure is not predicted
   below chance (MountainCar's). A wrong group that is at least
   half of the data cannot be told from the expert by likelihood.

The length rule (``length = "total"``, the default): every trusted
transition weighs the same in the fits (a short demonstration counts for its
few steps only), and a demonstration is trusted when its held-out
log-likelihood beats chance by more than ``evidence`` nats *in total*
(``Σ_t log pi(a_t|s_t) + T log |A| > evidence``). With ``evidence > 0`` a few
lucky steps of a short rollout are not evidence enough; the default is 0
(measured on the grid world's development seeds: its 8-step clean
demonstrations of a stochastic expert carry only a few nats each, and 3
nats dropped 12 of 30 clean ones on clean data, 0 nats none).
With ``length = "average"`` (the paper's per-demonstration average) the
test is the average per step beating chance, and the fits weigh
demonstrations equally whatever their length.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rment_plugin.crossfit import FitSettings, Tally, fit_policy, heldout
from rment_plugin.data import StackedDemos
from rment_plugin.likelihood import InnerFit
from rment_plugin.model import PolicyModel

#: Most rounds of the trust iteration and of the two-group hard EM.
MAX_ROUNDS = 20

#: How a two-group split is accepted (module docstring).
SPLIT_TESTS = ("either", "contradiction", "heldout")


@dataclass(frozen=True)
class TrustSettings:
    """Settings of the cross-fitted trust rule.

    Attributes:
        fit: How the policies are fitted (L2, length rule, folds).
        evidence: Nats by which a demonstration's total held-out
            log-likelihood must beat chance (length rule ``"total"``).
        split: Whether to look for a second coherent group (assumption 2).
        split_test: How a split is accepted, one of :data:`SPLIT_TESTS`.
        split_starts: Most EM starts tried, the members the pooled policy
            explains worst per step first, until a split is accepted.
        split_evidence: Nats per step, on the smaller group's transitions,
            of evidence a split needs: how far below chance the larger
            group's policy predicts it (``"contradiction"``), or how much
            better held out the two-group model explains it than the pooled
            one (``"heldout"``, which must also gain in total); ``"either"``
            takes the larger of the two.

    """

    fit: FitSettings = FitSettings()
    evidence: float = 0.0
    split: bool = True
    split_test: str = "either"
    split_evidence: float = 0.1
    split_starts: int = 3

    def __post_init__(self) -> None:
        if self.split_test not in SPLIT_TESTS:
            raise ValueError(f"split_test must be one of {SPLIT_TESTS}, got {self.split_test!r}.")
        if self.split_starts < 1:
            raise ValueError(f"split_starts must be >= 1, got {self.split_starts}.")


@dataclass(frozen=True)
class Trust:
    """The outcome of the rule.

    Attributes:
        trusted: Boolean mask ``(D,)`` of the trusted demonstrations.
        gains: Each demonstration's held-out log-likelihood minus chance's
            (total nats; per step with the ``"average"`` length rule), ``(D,)``.
        rounds: Rounds of the chance test.
        split_gain: The largest split evidence over the EM starts tried, in
            nats per step on the smaller group (see
            ``TrustSettings.split_evidence``; ``nan`` when no split was tried).
        split_dropped: Demonstrations dropped as the smaller coherent group.
        inner_fits: Policy fits over the whole rule.
        iterations: L-BFGS iterations over those fits.

    """

    trusted: np.ndarray
    gains: np.ndarray
    rounds: int
    split_gain: float
    split_dropped: int
    inner_fits: int
    iterations: int


def _gains(data: StackedDemos, totals: np.ndarray, length: str, model: PolicyModel) -> np.ndarray:
    gain = totals - data.lengths * model.chance(data)
    return gain / data.lengths if length == "average" else gain


def beats_chance(
    data: StackedDemos,
    start: np.ndarray,
    settings: TrustSettings,
    *,
    seed: int,
    tally: Tally | None = None,
) -> tuple[np.ndarray, np.ndarray, int, np.ndarray | None]:
    """Iterate the held-out chance test from ``start`` until the trusted set repeats.

    Only demonstrations of ``start`` can be trusted: after a split, a
    demonstration of the dropped group is not readmitted.

    Returns:
        The trusted mask, the last gains, the rounds taken, and the held-out
        totals of the trusted set when the last round scored exactly that set
        (``None`` otherwise).

    """
    candidates = np.asarray(start, dtype=bool)
    trusted = candidates.copy()
    threshold = 0.0 if settings.fit.length == "average" else settings.evidence
    gains = np.zeros(data.n_demos)
    rounds = 0
    seen: set[bytes] = set()
    while rounds < MAX_ROUNDS:
        rounds += 1
        totals = heldout(data, trusted, settings.fit, seed=seed, tally=tally).totals
        gains = _gains(data, totals, settings.fit.length, settings.fit.model)
        keep = (gains > threshold) & candidates
        if not keep.any():
            keep[int(np.argmax(np.where(candidates, gains, -np.inf)))] = True
        if np.array_equal(keep, trusted):
            return trusted, gains, rounds, totals
        if keep.tobytes() in seen:  # a cycle: stop at its current member
            return keep, gains, rounds, None
        seen.add(trusted.tobytes())
        trusted = keep
    return trusted, gains, rounds, None


def worst_explained(
    data: StackedDemos, members: np.ndarray, settings: FitSettings, tally: Tally | None = None
) -> np.ndarray:
    """Return the members, worst explained per step by their pooled policy first.

    They seed the second group of :func:`two_groups`: a minority policy is
    best seeded by one of its own demonstrations, which the pooled policy
    (fitted mostly to the majority) explains poorly.
    """
    pooled = fit_policy(data, members, settings, tally=tally)
    per_step = (
        np.bincount(
            data.demo,
            weights=settings.model.transition_log_likelihoods(data, pooled.params),
            minlength=data.n_demos,
        )
        / data.lengths
    )
    order = np.argsort(np.where(members, per_step, np.inf), kind="stable")
    return order[: int(members.sum())]


def two_groups(
    data: StackedDemos,
    members: np.ndarray,
    start: int,
    settings: FitSettings,
    tally: Tally | None = None,
) -> np.ndarray:
    """Split ``members`` into two coherent groups by hard EM; returns the second group's mask.

    The second group starts as the member ``start``; each round every member
    goes to the group whose policy explains its actions better, and both
    policies are refitted, until the groups repeat.
    """
    group_b = np.zeros(data.n_demos, dtype=bool)
    group_b[start] = True
    for _ in range(MAX_ROUNDS):
        group_a = members & ~group_b
        if not group_a.any() or not group_b.any():
            break
        fit_a = fit_policy(data, group_a, settings, tally=tally)
        fit_b = fit_policy(data, group_b, settings, tally=tally)
        delta = settings.model.transition_log_likelihoods(
            data, fit_b.params
        ) - settings.model.transition_log_likelihoods(data, fit_a.params)
        prefers_b = np.bincount(data.demo, weights=delta, minlength=data.n_demos) > 0
        proposal = members & prefers_b
        if np.array_equal(proposal, group_b):
            break
        group_b = proposal
    return group_b


def _split(
    data: StackedDemos,
    trusted: np.ndarray,
    start: int,
    pooled: np.ndarray,
    settings: TrustSettings,
    seed: int,
    tally: Tally | None,
) -> tuple[float, np.ndarray]:
    """Split the trusted demonstrations from ``start``: the split's evidence and the larger group.

    The evidence is in nats per step on the smaller group (``-inf`` when the
    EM leaves one group empty), by ``settings.split_test``; ``pooled`` holds
    the trusted demonstrations' held-out totals under one policy.
    """
    group_b = two_groups(data, trusted, start, settings.fit, tally)
    group_a = trusted & ~group_b
    if not group_a.any() or not group_b.any():
        return -np.inf, trusted
    larger_a = (group_a.sum(), data.lengths[group_a].sum()) >= (
        group_b.sum(),
        data.lengths[group_b].sum(),
    )
    kept, smaller = (group_a, group_b) if larger_a else (group_b, group_a)
    evidence, kept_fit = -np.inf, None
    if settings.split_test in ("heldout", "either"):
        kept_scores = heldout(data, kept, settings.fit, seed=seed, tally=tally)
        kept_fit = kept_scores.full  # the contradiction test's fit, not fitted twice
        split = np.where(
            smaller,
            heldout(data, smaller, settings.fit, seed=seed, tally=tally).totals,
            kept_scores.totals,
        )
        gain = split - pooled
        if gain[trusted].sum() > 0:
            evidence = float(gain[smaller].sum() / data.lengths[smaller].sum())
    if settings.split_test in ("contradiction", "either"):
        if kept_fit is None:
            kept_fit = fit_policy(data, kept, settings.fit, tally=tally)
        evidence = max(evidence, _contradiction(data, smaller, kept_fit, settings.fit.model))
    return evidence, kept


def _contradiction(
    data: StackedDemos, smaller: np.ndarray, kept_fit: InnerFit, model: PolicyModel
) -> float:
    """Nats per step by which the kept group's policy predicts the smaller group below chance."""
    rows = smaller[data.demo]
    log_likelihood = model.transition_log_likelihoods(data, kept_fit.params)[rows].sum()
    steps = data.lengths[smaller].sum()
    return float((steps * model.chance(data) - log_likelihood) / steps)


def crossfit_trust(data: StackedDemos, settings: TrustSettings, *, seed: int) -> Trust:
    """Apply the rule of this module to every demonstration.

    Args:
        data: The stacked demonstrations.
        settings: Rule settings.
        seed: Seed of the fold assignments.

    """
    tally = Tally()
    trusted, gains, rounds, pooled = beats_chance(
        data, np.ones(data.n_demos, dtype=bool), settings, seed=seed, tally=tally
    )
    split_gain, dropped = float("nan"), 0
    if settings.split and trusted.sum() >= 3:
        if pooled is None:  # the last round of the chance test scored another set
            pooled = heldout(data, trusted, settings.fit, seed=seed, tally=tally).totals
        starts = worst_explained(data, trusted, settings.fit, tally)[: settings.split_starts]
        for start in starts:
            evidence, kept = _split(data, trusted, int(start), pooled, settings, seed, tally)
            if np.isfinite(evidence):
                split_gain = evidence if np.isnan(split_gain) else max(split_gain, evidence)
            if evidence > settings.split_evidence:
                dropped = int(trusted.sum() - kept.sum())
                # The kept group is tested against chance again with its own fits.
                trusted, gains, more, _ = beats_chance(data, kept, settings, seed=seed, tally=tally)
                rounds += more
                break
    return Trust(
        trusted=trusted,
        gains=gains,
        rounds=rounds,
        split_gain=split_gain,
        split_dropped=dropped,
        inner_fits=tally.fits,
        iterations=tally.iterations,
    )
