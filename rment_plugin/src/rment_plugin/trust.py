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
   The EM is started from the demonstrations most contradicted by the
   others' single-demonstration policies (alone, and the first 1, 2, 4, ...
   together) and from those the pooled policy explains worst per step
   (:func:`split_starts`), and the split with the most evidence is taken.
   Measured on the development seeds, each test misses a case the other
   finds: a few short wrong rollouts predict each other held out worse than
   the pooled policy does (LunarLander's structured adversary), and a wrong
   policy in states where the expert's policy is unsure is not predicted
   below chance (MountainCar's). A wrong group that is at least
   half of the data cannot be told from the expert by likelihood.

   The same assumption guards the chance test itself. A few wrong
   demonstrations spread over states far wider than the expert's can hold
   the pooled policy (their states weigh most in a log-linear fit) and
   push the expert's demonstrations to chance, so that the test keeps the
   few and drops the many (fixed-horizon CartPole's structured adversary:
   its pole is 2 rad from upright on average, the expert's within 0.03 rad,
   and 2 such rollouts beside 10 clean ones were all it kept). So when the
   test drops more demonstrations than it keeps, the dropped ones are tested
   again on their own, and if more of them beat chance than it kept, they
   are the trusted set instead. Random labels and rollouts fail that test
   on their own too, so a majority of them stays dropped.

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

import dataclasses
from dataclasses import dataclass

import numpy as np

from rment_plugin.crossfit import FitSettings, HeldOut, Tally, fit_policy, heldout
from rment_plugin.data import StackedDemos
from rment_plugin.likelihood import InnerFit
from rment_plugin.model import PolicyModel

#: Most rounds of the trust iteration and of the two-group hard EM.
MAX_ROUNDS = 20

#: L-BFGS tolerance and iterations of the single-demonstration fits that only
#: rank the EM's starts (:func:`most_contradicted`): a separable demonstration
#: alone drives a tight fit through hundreds of iterations to move its
#: probabilities in the third decimal.
RANK_TOL, RANK_MAX_ITER = 1e-4, 100

#: Most single-demonstration policies that score the members (a seeded sample
#: beyond this): each scores every transition, so more would make the fit
#: time grow with the number of demonstrations times the transitions.
RANK_VOTERS = 32

#: Largest prefix of the contradicted ranking that starts the EM
#: (:func:`split_starts`): a fixed number of starts keeps the fit time linear
#: in the data. 8 is the largest wrong group of the development cells (10
#: clean + 8 adversarial rollouts) that only a start of all of it separates.
LARGEST_PREFIX = 8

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
        split_starts: Members taken from each ranking of
            :func:`split_starts` to start the EM (and prefixes of the first).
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
            A held-out gain at most ``split_evidence`` enters it without the
            held-out test's condition on the total, which is checked only
            where it can decide (:func:`_split`).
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
) -> tuple[np.ndarray, np.ndarray, int, HeldOut | None]:
    """Iterate the held-out chance test from ``start`` until the trusted set repeats.

    Only demonstrations of ``start`` can be trusted: after a split, a
    demonstration of the dropped group is not readmitted.

    Returns:
        The trusted mask, the last gains, the rounds taken, and the held-out
        scores of the trusted set when the last round scored exactly that set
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
        scores = heldout(data, trusted, settings.fit, seed=seed, tally=tally)
        gains = _gains(data, scores.totals, settings.fit.length, settings.fit.model)
        keep = (gains > threshold) & candidates
        if not keep.any():
            keep[int(np.argmax(np.where(candidates, gains, -np.inf)))] = True
        if np.array_equal(keep, trusted):
            return trusted, gains, rounds, scores
        if keep.tobytes() in seen:  # a cycle: stop at its current member
            return keep, gains, rounds, None
        seen.add(trusted.tobytes())
        trusted = keep
    return trusted, gains, rounds, None


def worst_explained(
    data: StackedDemos,
    members: np.ndarray,
    settings: FitSettings,
    tally: Tally | None = None,
    pooled: InnerFit | None = None,
) -> np.ndarray:
    """Return the members, worst explained per step by their pooled policy first.

    A minority policy is best seeded by one of its own demonstrations, which
    the pooled policy (fitted mostly to the majority) explains poorly where
    the two policies share states. ``pooled`` is that policy's fit when the
    caller has it (the chance test's last round fitted it), else it is fitted.
    """
    if pooled is None:
        pooled = fit_policy(data, members, settings, tally=tally)
    per_step = data.per_demo(settings.model.transition_log_likelihoods(data, pooled.params))
    per_step = per_step / data.lengths
    order = np.argsort(np.where(members, per_step, np.inf), kind="stable")
    return order[: int(members.sum())]


def most_contradicted(
    data: StackedDemos,
    members: np.ndarray,
    settings: FitSettings,
    *,
    seed: int,
    tally: Tally | None = None,
    singles: dict[int, np.ndarray] | None = None,
) -> np.ndarray:
    """Return the members, most contradicted per step by the others' single-demonstration policies.

    Each member's policy (of at most :data:`RANK_VOTERS` members, a sample
    seeded by ``seed``) is fitted to that demonstration alone and scores
    every other member; a member's contradiction is the nats by which those
    policies predict it below chance, summed over them, per step of it. A
    policy fitted to one demonstration is near chance outside the states it
    visited, so only shared states count, and under assumption 2 a member of
    the smaller group is contradicted by more of them. This finds a wrong
    group whose own states the pooled policy explains well (the grid world's
    adversary, in the upper-left corner nobody else visits), which
    :func:`worst_explained` ranks last. ``singles``, when given, receives
    each voter's (loose) single-demonstration fit, by demonstration.
    """
    chance = settings.model.chance(data)
    loose = dataclasses.replace(settings, tol=RANK_TOL, max_iter=RANK_MAX_ITER)
    shortfall = np.zeros(data.n_demos)
    voters = np.flatnonzero(members)
    if len(voters) > RANK_VOTERS:
        voters = np.sort(np.random.default_rng(seed).choice(voters, RANK_VOTERS, replace=False))
    for d in voters:
        alone = np.zeros(data.n_demos, dtype=bool)
        alone[d] = True
        fit = fit_policy(data, alone, loose, tally=tally)
        if singles is not None:
            singles[int(d)] = fit.params
        below = data.lengths * chance - data.per_demo(
            settings.model.transition_log_likelihoods(data, fit.params)
        )
        below[d] = 0.0
        shortfall += np.maximum(below, 0.0)
    order = np.argsort(np.where(members, -shortfall / data.lengths, np.inf), kind="stable")
    return order[: int(members.sum())]


def split_starts(
    data: StackedDemos,
    members: np.ndarray,
    settings: FitSettings,
    n_starts: int,
    *,
    seed: int,
    tally: Tally | None = None,
    pooled: InnerFit | None = None,
    singles: dict[int, np.ndarray] | None = None,
) -> list[np.ndarray]:
    """The EM's first second groups (sorted member indices), without repeats.

    From :func:`most_contradicted`, which finds wrong groups in states of
    their own: each of its first ``n_starts`` members alone, then its first
    1, 2, 4, ... members together (up to :data:`LARGEST_PREFIX`, each strictly
    smaller than half the members, the largest group the rule may drop); from
    :func:`worst_explained`, which finds wrong groups in the expert's states,
    each of its first ``n_starts`` alone. The prefixes because the EM started
    from one wrong demonstration often stops with part of its group (the
    larger group's policy, fitted to the rest of it, has memorized their
    states), and which part differs with the start. Measured on the grid
    world's adversary, development seeds 100-107, k = 2-8: cells with an
    adversarial rollout kept 12 of 32 from the single starts, 6 from the
    prefixes 1, 2, 4, 4 from both; with the prefix of 8 as well (k = 8, 18
    trusted), 5 of 100 adversarial rollouts kept on seeds 103-107 instead of
    18 (benchmarks/results/rment-dev-choices). ``pooled`` is passed on to
    :func:`worst_explained`, ``singles`` to :func:`most_contradicted`.
    """
    contradicted = most_contradicted(
        data, members, settings, seed=seed, tally=tally, singles=singles
    )
    worst = worst_explained(data, members, settings, tally, pooled)
    groups = (
        [contradicted[i : i + 1] for i in range(n_starts)]
        + [
            contradicted[: 2**i]
            for i in range(LARGEST_PREFIX.bit_length())
            if 2 ** (i + 1) < int(members.sum())
        ]
        + [worst[i : i + 1] for i in range(n_starts)]
    )
    starts: dict[tuple[int, ...], np.ndarray] = {}
    for group in groups:
        if len(group):
            starts.setdefault(tuple(sorted(group.tolist())), np.sort(group))
    return list(starts.values())


@dataclass(frozen=True)
class Groups:
    """The outcome of :func:`two_groups`.

    Attributes:
        second: Boolean mask ``(D,)`` of the second group.
        fits: The EM's last policy fits by group (``mask.tobytes()``), when
            they are fits to exactly the returned groups; empty otherwise.

    """

    second: np.ndarray
    fits: dict[bytes, InnerFit]


def two_groups(
    data: StackedDemos,
    members: np.ndarray,
    start: int | np.ndarray,
    settings: FitSettings,
    tally: Tally | None = None,
    warm: tuple[np.ndarray | None, np.ndarray | None] = (None, None),
) -> Groups:
    """Split ``members`` into two coherent groups by hard EM.

    The second group starts as the member(s) ``start``; each round every member
    goes to the group whose policy explains its actions better, and both
    policies are refitted (from the last round's), until the groups repeat.
    ``warm`` holds parameters near the first round's fits of the rest and of
    ``start`` (their minimizers are unique: a start changes only the cost).
    """
    group_b = np.zeros(data.n_demos, dtype=bool)
    group_b[start] = True
    start_a, start_b = warm
    for _ in range(MAX_ROUNDS):
        group_a = members & ~group_b
        if not group_a.any() or not group_b.any():
            break
        # Each round's groups differ from the last round's by a few members,
        # so the last round's policies are close to this round's.
        fit_a = fit_policy(data, group_a, settings, start=start_a, tally=tally)
        fit_b = fit_policy(data, group_b, settings, start=start_b, tally=tally)
        start_a, start_b = fit_a.params, fit_b.params
        delta = settings.model.transition_log_likelihoods(
            data, fit_b.params
        ) - settings.model.transition_log_likelihoods(data, fit_a.params)
        prefers_b = data.per_demo(delta) > 0
        proposal = members & prefers_b
        if np.array_equal(proposal, group_b):
            return Groups(group_b, {group_a.tobytes(): fit_a, group_b.tobytes(): fit_b})
        group_b = proposal
    return Groups(group_b, {})


def _split(
    data: StackedDemos,
    trusted: np.ndarray,
    group_b: np.ndarray,
    pooled: np.ndarray,
    settings: TrustSettings,
    seed: int,
    tally: Tally | None,
    best: float = -np.inf,
    fits: dict[bytes, InnerFit] | None = None,
) -> tuple[float, np.ndarray]:
    """The evidence of splitting the trusted demonstrations into ``group_b`` and the rest.

    Returns the evidence, in nats per step on the smaller group (``-inf``
    when one group is empty), by ``settings.split_test``, and the larger
    group; ``pooled`` holds the trusted demonstrations' held-out totals
    under one policy. The held-out test's condition on the total needs the
    larger group's folds, the most expensive fits here, and it is checked
    only where it can decide: when the smaller group's gain is above both
    ``best`` (the best split so far) and ``split_evidence``. A gain at most
    ``split_evidence`` is returned unchecked (it is reported, never acted on).
    ``fits`` are policy fits already made to either group, by mask bytes
    (:class:`Groups`).
    """
    group_a = trusted & ~group_b
    if not group_a.any() or not group_b.any():
        return -np.inf, trusted
    larger_a = (group_a.sum(), data.lengths[group_a].sum()) >= (
        group_b.sum(),
        data.lengths[group_b].sum(),
    )
    kept, smaller = (group_a, group_b) if larger_a else (group_b, group_a)
    fits = fits or {}
    evidence, kept_fit = -np.inf, fits.get(kept.tobytes())
    if settings.split_test in ("heldout", "either"):
        own = _own_heldout(data, smaller, settings.fit, seed, tally, fits.get(smaller.tobytes()))
        gain = float((own - pooled)[smaller].sum() / data.lengths[smaller].sum())
        if gain <= settings.split_evidence:
            evidence = gain
        elif gain > best:
            kept_scores = heldout(data, kept, settings.fit, seed=seed, tally=tally, full=kept_fit)
            kept_fit = kept_scores.full  # the contradiction test's fit, not fitted twice
            if (np.where(smaller, own, kept_scores.totals) - pooled)[trusted].sum() > 0:
                evidence = gain
    if settings.split_test in ("contradiction", "either"):
        if kept_fit is None:
            kept_fit = fit_policy(data, kept, settings.fit, tally=tally)
        evidence = max(evidence, _contradiction(data, smaller, kept_fit, settings.fit.model))
    return evidence, kept


def _own_heldout(
    data: StackedDemos,
    group: np.ndarray,
    settings: FitSettings,
    seed: int,
    tally: Tally | None,
    full: InnerFit | None,
) -> np.ndarray:
    """Held-out totals of a group's members under fits to the group's other members.

    A lone demonstration has nothing else to learn from and is scored at
    chance (as :func:`rment_plugin.crossfit.heldout` scores it), without a fit:
    most EM starts on clean data end with one demonstration apart. ``full``
    is the group's fit when the caller has it.
    """
    if group.sum() > 1:
        return heldout(data, group, settings, seed=seed, tally=tally, full=full).totals
    return data.lengths * settings.model.chance(data)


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
    if (~trusted).sum() > trusted.sum():
        # A few demonstrations far from the others' states can dominate the
        # pooled fit (high leverage) and push the rest to chance; if the
        # dropped majority vouches for itself, it is the larger coherent group.
        alone, alone_gains, more, alone_pooled = beats_chance(
            data, ~trusted, settings, seed=seed, tally=tally
        )
        rounds += more
        if alone.sum() > trusted.sum():
            trusted, gains, pooled = alone, alone_gains, alone_pooled
    split_gain, dropped = float("nan"), 0
    if settings.split and trusted.sum() >= 3:
        if pooled is None:  # the last round of the chance test scored another set
            pooled = heldout(data, trusted, settings.fit, seed=seed, tally=tally)
        best, kept = -np.inf, trusted
        tried: set[bytes] = set()
        singles: dict[int, np.ndarray] = {}
        starts = split_starts(
            data,
            trusted,
            settings.fit,
            settings.split_starts,
            seed=seed,
            tally=tally,
            pooled=pooled.full,
            singles=singles,
        )
        for start in starts:
            # The rest is nearly all the trusted (the pooled fit); a lone
            # start was fitted alone by the ranking.
            alone = singles.get(int(start[0])) if len(start) == 1 else None
            warm = (pooled.full.params, alone)
            groups = two_groups(data, trusted, start, settings.fit, tally, warm)
            group_b = groups.second
            if group_b.tobytes() in tried:  # an earlier start's EM found this split
                continue
            tried.update({group_b.tobytes(), (trusted & ~group_b).tobytes()})
            evidence, group = _split(
                data, trusted, group_b, pooled.totals, settings, seed, tally, best, groups.fits
            )
            if evidence > best:
                best, kept = evidence, group
        if np.isfinite(best):
            split_gain = best
        if best > settings.split_evidence:
            dropped = int(trusted.sum() - kept.sum())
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
