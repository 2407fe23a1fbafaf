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
   chance. Such a group is found as a two-component mixture of log-linear
   policies over whole demonstrations (hard EM: each demonstration goes to
   the policy that explains its actions better, each policy is refitted to
   its members), and the split is accepted only when it explains the
   demonstrations better *held out* than the pooled policy does, by more
   than ``split_evidence`` nats per trusted demonstration. Then the larger
   group (by number of demonstrations) is kept. A wrong group that is at
   least half of the data cannot be told from the expert by likelihood.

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
from rment_plugin.model import PolicyModel

#: Most rounds of the trust iteration and of the two-group hard EM.
MAX_ROUNDS = 20


@dataclass(frozen=True)
class TrustSettings:
    """Settings of the cross-fitted trust rule.

    Attributes:
        fit: How the policies are fitted (L2, length rule, folds).
        evidence: Nats by which a demonstration's total held-out
            log-likelihood must beat chance (length rule ``"total"``).
        split: Whether to look for a second coherent group (assumption 2).
        split_evidence: Held-out nats per step, on the smaller group's
            transitions, by which the two-group model must beat the pooled
            one to accept a split (and it must gain in total).

    """

    fit: FitSettings = FitSettings()
    evidence: float = 0.0
    split: bool = True
    split_evidence: float = 0.1


@dataclass(frozen=True)
class Trust:
    """The outcome of the rule.

    Attributes:
        trusted: Boolean mask ``(D,)`` of the trusted demonstrations.
        gains: Each demonstration's held-out log-likelihood minus chance's
            (total nats; per step with the ``"average"`` length rule), ``(D,)``.
        rounds: Rounds of the chance test.
        split_gain: Held-out nats per step the two-group split gained over
            the pooled policy on the smaller group (``nan`` when no split was tried).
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


def two_groups(
    data: StackedDemos, members: np.ndarray, settings: FitSettings, tally: Tally | None = None
) -> np.ndarray:
    """Split ``members`` into two coherent groups by hard EM; returns the second group's mask.

    The second group starts as the member the pooled policy explains worst
    (per step), so a minority policy is seeded by one of its own
    demonstrations.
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
    group_b = np.zeros(data.n_demos, dtype=bool)
    group_b[int(np.argmin(np.where(members, per_step, np.inf)))] = True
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
        group_b = two_groups(data, trusted, settings.fit, tally)
        group_a = trusted & ~group_b
        if group_a.any() and group_b.any():
            if pooled is None:
                pooled = heldout(data, trusted, settings.fit, seed=seed, tally=tally).totals
            split = np.where(
                group_a,
                heldout(data, group_a, settings.fit, seed=seed, tally=tally).totals,
                heldout(data, group_b, settings.fit, seed=seed, tally=tally).totals,
            )
            gain = split - pooled
            larger_a = (group_a.sum(), data.lengths[group_a].sum()) >= (
                group_b.sum(),
                data.lengths[group_b].sum(),
            )
            kept, smaller = (group_a, group_b) if larger_a else (group_b, group_a)
            split_gain = float(gain[smaller].sum() / data.lengths[smaller].sum())
            if split_gain > settings.split_evidence and gain[trusted].sum() > 0:
                dropped = int(smaller.sum())
                # The kept group is tested against chance again with its own fits.
                trusted, gains, more, _ = beats_chance(data, kept, settings, seed=seed, tally=tally)
                rounds += more
    return Trust(
        trusted=trusted,
        gains=gains,
        rounds=rounds,
        split_gain=split_gain,
        split_dropped=dropped,
        inner_fits=tally.fits,
        iterations=tally.iterations,
    )
