"""The cross-fitted trust rule: held-out scores, the length rule, the coherent-group split."""

from __future__ import annotations

import numpy as np
import pytest

from rment_plugin.crossfit import (
    FitSettings,
    Tally,
    fit_policy,
    fold_of,
    heldout,
    heldout_log_likelihood,
)
from rment_plugin.data import StackedDemos
from rment_plugin.trust import (
    TrustSettings,
    _split,
    beats_chance,
    crossfit_trust,
    most_contradicted,
    split_starts,
    two_groups,
    worst_explained,
)


def _demos(groups: list[tuple[np.ndarray, np.ndarray, int, int]], seed: int) -> StackedDemos:
    """Demonstrations of log-linear policies: (params, state offset, count, length) per group."""
    rng = np.random.default_rng(seed)
    features, actions, lengths = [], [], []
    for params, offset, count, length in groups:
        for _ in range(count):
            x = np.concatenate([rng.normal(size=(length, 2)) + offset, np.ones((length, 1))], 1)
            logits = x @ params
            p = np.exp(logits - logits.max(axis=1, keepdims=True))
            p /= p.sum(axis=1, keepdims=True)
            actions.append((p.cumsum(axis=1) < rng.random((length, 1))).sum(axis=1))
            features.append(x)
            lengths.append(length)
    lengths_arr = np.array(lengths)
    return StackedDemos(
        np.concatenate(features),
        np.concatenate(actions),
        np.repeat(np.arange(len(lengths)), lengths_arr),
        lengths_arr,
        3,
    )


EXPERT = np.array([[4.0, -4.0, 0.0], [0.0, 4.0, -4.0], [0.0, 0.0, 0.0]])


def test_folds_are_balanced_whole_demonstrations_and_seeded() -> None:
    folds = fold_of(11, 5, seed=0)
    assert sorted(np.bincount(folds).tolist()) == [2, 2, 2, 2, 3]
    np.testing.assert_array_equal(folds, fold_of(11, 5, seed=0))
    assert not np.array_equal(folds, fold_of(11, 5, seed=1))


def test_held_out_scores_come_from_fits_without_the_demonstration() -> None:
    from scipy.optimize import minimize

    data = _demos([(EXPERT, np.zeros(2), 4, 30)], seed=0)
    settings = FitSettings(folds=4)  # 4 trusted demonstrations: leave-one-out
    scores = heldout(data, np.ones(4, dtype=bool), settings, seed=0).totals

    def log_probs(theta, x):
        z = x @ theta.reshape(3, 3)
        return z - np.log(np.exp(z).sum(axis=1, keepdims=True))

    for d in range(4):
        # An independent fit to the other three: every transition weighs the
        # same ("total" length rule), L2 1e-3.
        x, a = data.features[data.demo != d], data.actions[data.demo != d]

        def loss(theta, x=x, a=a):
            return -log_probs(theta, x)[np.arange(len(a)), a].mean() + 5e-4 * theta @ theta

        theta = minimize(loss, np.zeros(9), method="BFGS", options={"gtol": 1e-9}).x
        own = data.demo == d
        expected = log_probs(theta, data.features[own])[np.arange(own.sum()), data.actions[own]]
        assert scores[d] == pytest.approx(expected.sum(), abs=1e-3)


def test_the_feature_choice_score_is_the_held_out_likelihood_per_trusted_step() -> None:
    from scipy.optimize import minimize

    data = _demos([(EXPERT, np.zeros(2), 6, 30)], seed=2)
    trusted = np.array([True] * 5 + [False])  # the last one is neither fitted nor scored
    settings = FitSettings(folds=2, tol=1e-9)
    score = heldout_log_likelihood(data, trusted, settings, seed=0)

    def log_probs(theta, x):
        z = x @ theta.reshape(3, 3)
        return z - np.log(np.exp(z).sum(axis=1, keepdims=True))

    folds = np.full(6, -1)
    folds[:5] = fold_of(5, 2, seed=0)
    total = 0.0
    for k in range(2):
        rows = (folds[data.demo] != k) & trusted[data.demo]
        x, a = data.features[rows], data.actions[rows]

        def loss(theta, x=x, a=a):
            return -log_probs(theta, x)[np.arange(len(a)), a].mean() + 5e-4 * theta @ theta

        theta = minimize(loss, np.zeros(9), method="BFGS", options={"gtol": 1e-9}).x
        held = folds[data.demo] == k
        total += log_probs(theta, data.features[held])[
            np.arange(held.sum()), data.actions[held]
        ].sum()
    assert score == pytest.approx(total / 150, abs=1e-5)


def test_the_demo_median_score_is_the_median_of_the_held_out_demonstration_averages() -> None:
    from scipy.optimize import minimize

    # Three short demonstrations near the origin and three long ones far from
    # it: the total per transition and the median of the demonstrations'
    # averages weigh them differently.
    data = _demos([(EXPERT, np.zeros(2), 3, 20), (EXPERT, np.full(2, 3.0), 3, 50)], seed=4)
    trusted = np.ones(6, dtype=bool)
    settings = FitSettings(folds=2, tol=1e-9)
    median = heldout_log_likelihood(data, trusted, settings, seed=0, statistic="demo-median")
    per_step = heldout_log_likelihood(data, trusted, settings, seed=0)

    def log_probs(theta, x):
        z = x @ theta.reshape(3, 3)
        return z - np.log(np.exp(z).sum(axis=1, keepdims=True))

    folds = fold_of(6, 2, seed=0)
    totals = np.zeros(6)
    for k in range(2):
        rows = folds[data.demo] != k
        x, a = data.features[rows], data.actions[rows]

        def loss(theta, x=x, a=a):
            return -log_probs(theta, x)[np.arange(len(a)), a].mean() + 5e-4 * theta @ theta

        theta = minimize(loss, np.zeros(9), method="BFGS", options={"gtol": 1e-9}).x
        for d in np.flatnonzero(folds == k):
            own = data.demo == d
            totals[d] = log_probs(theta, data.features[own])[
                np.arange(own.sum()), data.actions[own]
            ].sum()
    lengths = np.array([20] * 3 + [50] * 3)
    assert median == pytest.approx(np.median(totals / lengths), abs=1e-5)
    assert per_step == pytest.approx(totals.sum() / lengths.sum(), abs=1e-5)
    assert abs(median - per_step) > 1e-3
    with pytest.raises(ValueError, match="statistic must be one of"):
        heldout_log_likelihood(data, trusted, settings, seed=0, statistic="mean")


def test_length_rule_needs_evidence_in_total_not_a_lucky_average() -> None:
    # Six long expert demonstrations and one 2-step random rollout whose two
    # actions happen to be the ones the expert would most likely take there.
    data = _demos([(EXPERT, np.zeros(2), 6, 60)], seed=1)
    x = np.array([[2.0, -1.0, 1.0], [-1.0, 2.0, 1.0]])
    lucky = np.argmax(x @ EXPERT, axis=1)
    data = StackedDemos(
        np.concatenate([data.features, x]),
        np.concatenate([data.actions, lucky]),
        np.concatenate([data.demo, [6, 6]]),
        np.concatenate([data.lengths, [2]]),
        3,
    )
    total = crossfit_trust(
        data, TrustSettings(fit=FitSettings(length="total"), evidence=3.0), seed=0
    )
    average = crossfit_trust(data, TrustSettings(fit=FitSettings(length="average")), seed=0)
    assert total.trusted.tolist() == [True] * 6 + [False]
    assert 0.0 < total.gains[6] < 3.0  # beats chance, but by less than 3 nats of evidence
    assert average.trusted.tolist() == [True] * 7
    assert (total.gains[:6] > 3.0).all()


def test_a_coherent_minority_is_split_off_and_dropped() -> None:
    # Six expert demonstrations and three of a permuted expert that visits
    # states of its own: held out, the three predict each other better than
    # chance, so only the two-group split can drop them.
    adversary = EXPERT[:, ::-1]
    data = _demos([(EXPERT, np.zeros(2), 6, 40), (adversary, np.array([1.5, 1.5]), 3, 40)], 2)
    kept = crossfit_trust(data, TrustSettings(split=False), seed=0)
    assert kept.trusted.all() and (kept.gains[6:] > 0.0).all()
    split = crossfit_trust(data, TrustSettings(split=True), seed=0)
    assert split.trusted.tolist() == [True] * 6 + [False] * 3
    assert split.split_dropped == 3 and split.split_gain > TrustSettings().split_evidence


def _rescaled(data: StackedDemos, scale: np.ndarray) -> StackedDemos:
    """``data`` with each demonstration's states (not the constant) times ``scale[d]``."""
    features = data.features.copy()
    features[:, :2] *= scale[data.demo][:, None]
    return StackedDemos(features, data.actions, data.demo, data.lengths, data.n_actions)


def test_a_wide_minority_that_holds_the_pooled_policy_is_dropped_not_the_majority() -> None:
    # Ten expert demonstrations in states 0.1 wide (a sharp policy there) and
    # two of the opposite policy spread 30 times wider: the wide pair holds
    # the pooled fit, which predicts the ten at chance, so the chance test
    # alone keeps the pair. The ten, scored on their own, vouch for each other.
    data = _demos([(EXPERT, np.zeros(2), 10, 40), (-EXPERT, np.zeros(2), 2, 40)], seed=0)
    data = _rescaled(data, np.array([0.1] * 10 + [3.0] * 2))
    everyone = np.ones(12, dtype=bool)
    chance_test_alone, *_ = beats_chance(data, everyone, TrustSettings(), seed=0)
    assert chance_test_alone.tolist() == [False] * 10 + [True] * 2
    result = crossfit_trust(data, TrustSettings(), seed=0)
    assert result.trusted.tolist() == [True] * 10 + [False] * 2
    assert (result.gains[:10] > 0.0).all()


def test_a_dropped_majority_of_random_labels_stays_dropped() -> None:
    # Four expert demonstrations and six of uniformly random actions in the
    # same states: the six are the dropped majority, and alone they predict
    # each other no better than chance, so the four stay the trusted group.
    data = _demos([(EXPERT, np.zeros(2), 4, 40), (np.zeros((3, 3)), np.zeros(2), 6, 40)], seed=0)
    result = crossfit_trust(data, TrustSettings(), seed=0)
    assert result.trusted.tolist() == [True] * 4 + [False] * 6


def test_a_wrong_pair_the_held_out_test_keeps_is_split_off_by_contradiction() -> None:
    # Two permuted-expert demonstrations far from the expert's states: they
    # vouch for each other held out, and the two-group model explains them no
    # better held out than the pooled policy does, so the first split test
    # keeps them; the expert group's policy predicts them far below chance.
    adversary = EXPERT[:, ::-1]
    data = _demos([(EXPERT, np.zeros(2), 6, 40), (adversary, np.array([3.5, 3.5]), 2, 40)], 0)
    heldout_test = crossfit_trust(data, TrustSettings(split_test="heldout"), seed=0)
    assert heldout_test.trusted.all() and heldout_test.split_dropped == 0
    for test in ("contradiction", "either"):
        split = crossfit_trust(data, TrustSettings(split_test=test), seed=0)
        assert split.trusted.tolist() == [True] * 6 + [False] * 2
        assert split.split_dropped == 2


def test_the_contradiction_is_the_kept_groups_policy_against_chance() -> None:
    from scipy.optimize import minimize

    adversary = EXPERT[:, ::-1]
    data = _demos([(EXPERT, np.zeros(2), 6, 40), (adversary, np.array([3.5, 3.5]), 2, 40)], 0)
    result = crossfit_trust(data, TrustSettings(split_test="contradiction"), seed=0)
    kept = data.demo < 6

    def log_probs(theta, x):
        z = x @ theta.reshape(3, 3)
        return z - np.log(np.exp(z).sum(axis=1, keepdims=True))

    x, a = data.features[kept], data.actions[kept]

    def loss(theta):
        # Every kept transition weighs the same (length rule "total"), L2 1e-3 / 2.
        return -log_probs(theta, x)[np.arange(len(a)), a].mean() + 5e-4 * theta @ theta

    theta = minimize(loss, np.zeros(9), method="BFGS", options={"gtol": 1e-9}).x
    held = ~kept
    rows = np.arange(held.sum())
    log_likelihood = log_probs(theta, data.features[held])[rows, data.actions[held]]
    # Far from the expert states small differences of the fitted weights are
    # magnified, so the match is relative (the solver stops at tol 1e-6).
    assert result.split_gain == pytest.approx(np.log(1 / 3) - log_likelihood.mean(), rel=2e-3)


def test_the_em_starts_are_the_members_worst_explained_by_the_pooled_policy() -> None:
    from scipy.optimize import minimize

    adversary = EXPERT[:, ::-1]
    data = _demos([(EXPERT, np.zeros(2), 5, 30), (adversary, np.array([1.0, 1.0]), 2, 30)], 4)
    members = np.array([True] * 6 + [False])  # the last one is not a member
    order = worst_explained(data, members, FitSettings())

    def log_probs(theta, x):
        z = x @ theta.reshape(3, 3)
        return z - np.log(np.exp(z).sum(axis=1, keepdims=True))

    rows = members[data.demo]
    x, a = data.features[rows], data.actions[rows]

    def loss(theta):
        return -log_probs(theta, x)[np.arange(len(a)), a].mean() + 5e-4 * theta @ theta

    theta = minimize(loss, np.zeros(9), method="BFGS", options={"gtol": 1e-9}).x
    steps = log_probs(theta, data.features)[np.arange(len(data.actions)), data.actions]
    per_step = [steps[data.demo == d].mean() for d in range(6)]
    assert order.tolist() == np.argsort(per_step).tolist()
    assert order[0] == 5  # the adversary among the members is explained worst


def test_a_held_out_gain_below_the_evidence_is_reported_without_the_larger_groups_folds() -> None:
    data = _demos([(EXPERT, np.zeros(2), 8, 40)], seed=3)
    trusted = np.ones(8, dtype=bool)
    settings = TrustSettings(split_test="heldout")
    pooled = heldout(data, trusted, settings.fit, seed=0).totals
    group = np.isin(np.arange(8), [1, 4, 6])
    own = heldout(data, group, settings.fit, seed=0).totals
    gain = (own - pooled)[group].sum() / data.lengths[group].sum()
    assert gain <= settings.split_evidence  # one expert's demonstrations: no evidence

    tally = Tally()
    evidence, kept = _split(data, trusted, group, pooled, settings, 0, tally)
    assert evidence == pytest.approx(gain, abs=1e-12)
    assert kept.tolist() == (~group).tolist()
    assert tally.fits == 4  # the group's full fit and its 3 folds, none of the other 5
    # Above the evidence needed the larger group's folds decide (its full fit and 5 folds).
    lenient = TrustSettings(split_test="heldout", split_evidence=gain - 1.0)
    tally = Tally()
    _split(data, trusted, group, pooled, lenient, 0, tally)
    assert tally.fits == 4 + 6


def test_the_em_hands_on_its_last_fits_only_when_they_fit_the_groups_it_returns() -> None:
    adversary = EXPERT[:, ::-1]
    data = _demos([(EXPERT, np.zeros(2), 6, 40), (adversary, np.zeros(2), 3, 40)], 0)
    members = np.ones(9, dtype=bool)
    settings = FitSettings()
    groups = two_groups(data, members, 7, settings)
    assert groups.second.tolist() == [False] * 6 + [True] * 3
    for group in (groups.second, members & ~groups.second):
        cold = fit_policy(data, group, settings)  # from zeros, not warm-started
        assert groups.fits[group.tobytes()].value == pytest.approx(cold.value, abs=1e-6)
    # Stopped by the round limit, the EM has not fitted the groups it returns.
    from rment_plugin import trust

    limit, trust.MAX_ROUNDS = trust.MAX_ROUNDS, 1
    try:
        assert two_groups(data, members, 7, settings).fits == {}
    finally:
        trust.MAX_ROUNDS = limit


def test_an_unknown_split_test_is_rejected() -> None:
    with pytest.raises(ValueError, match="split_test must be one of"):
        TrustSettings(split_test="bic")


def test_clean_demonstrations_are_not_split() -> None:
    data = _demos([(EXPERT, np.zeros(2), 8, 40)], seed=3)
    result = crossfit_trust(data, TrustSettings(), seed=0)
    assert result.trusted.all() and result.split_dropped == 0
    assert result.split_gain < TrustSettings().split_evidence


def test_an_empty_trusted_set_is_rejected() -> None:
    data = _demos([(EXPERT, np.zeros(2), 2, 5)], seed=0)
    with pytest.raises(ValueError, match="At least one demonstration must be trusted."):
        heldout(data, np.zeros(2, dtype=bool), FitSettings(), seed=0)


def test_most_contradicted_sums_the_single_demonstration_policies_shortfall() -> None:
    from scipy.optimize import minimize

    adversary = EXPERT[:, ::-1]
    data = _demos([(EXPERT, np.zeros(2), 5, 30), (adversary, np.array([1.0, 1.0]), 2, 30)], 4)
    members = np.array([True] * 6 + [False])  # the last one is not a member
    order = most_contradicted(data, members, FitSettings(), seed=0)

    def log_probs(theta, x):
        z = x @ theta.reshape(3, 3)
        return z - np.log(np.exp(z).sum(axis=1, keepdims=True))

    shortfall = np.zeros(6)
    for d in range(6):
        own = data.demo == d
        x, a = data.features[own], data.actions[own]

        def loss(theta, x=x, a=a):
            return -log_probs(theta, x)[np.arange(len(a)), a].mean() + 5e-4 * theta @ theta

        theta = minimize(loss, np.zeros(9), method="BFGS", options={"gtol": 1e-9}).x
        steps = log_probs(theta, data.features)[np.arange(len(data.actions)), data.actions]
        for e in range(6):
            if e != d:
                shortfall[e] += max(0.0, -30 * np.log(3) - steps[data.demo == e].sum())
    assert order.tolist() == np.argsort(-shortfall / 30, kind="stable").tolist()
    assert order[0] == 5  # the adversary among the members is contradicted most


def _grid_adversary(seed: int, k: int) -> tuple[StackedDemos, np.ndarray, TrustSettings]:
    """The grid world's 10 clean + ``k`` structured-adversary demonstrations, as RM-ENT stacks them.

    Returns the data on the trust rule's feature map, the corrupted mask and
    RM-ENT's default trust settings.
    """
    from harness import plugins
    from harness.demos import generate
    from rment_plugin.data import stack_demos, stack_observations
    from rment_plugin.learner import _candidate_maps
    from rment_plugin.options import RMENTOptions

    spec = plugins.get_env("gridworld")
    clean = generate(spec, 10, seed=seed)
    demos = plugins.make_corruption("structured-adversary").apply(clean, spec, k, seed=seed)
    trajectories, bad = list(demos.trajectories), np.asarray(demos.corrupted, dtype=bool)
    options = RMENTOptions()
    trust_map = next(iter(_candidate_maps(spec.task(), options).values()))
    data = stack_demos(trajectories, trust_map.fit(stack_observations(trajectories)), 4)
    return data, bad, options.trust_settings()


def test_the_grid_worlds_adversary_in_its_own_corner_is_split_off() -> None:
    # The permuted expert walks up the left wall into a corner the expert never
    # visits, where the pooled policy (trained there by it alone) explains it
    # well: the members explained worst are clean, and the EM started from
    # them never separates the adversary. The clean demonstrations' own
    # policies contradict it in the states they share, so it is ranked first.
    data, bad, settings = _grid_adversary(100, 4)
    everyone = np.ones(data.n_demos, dtype=bool)
    worst = worst_explained(data, everyone, settings.fit)
    assert not bad[worst[:3]].any()
    assert not np.array_equal(two_groups(data, everyone, int(worst[0]), settings.fit).second, bad)
    assert bad[most_contradicted(data, everyone, settings.fit, seed=100)[:4]].all()
    result = crossfit_trust(data, settings, seed=100)
    np.testing.assert_array_equal(result.trusted, ~bad)
    assert result.split_dropped == 4


def test_the_grid_worlds_adversary_kept_in_part_from_small_starts_is_dropped_whole() -> None:
    # Development seed 103, 8 adversarial rollouts among 18: the ranking puts
    # all 8 first, but the EM started from 1, 2 or 4 of them stops with part
    # of the group (the clean policy, fitted to the rest of it, has memorized
    # their states). Only the prefix of 8, below half of 18, separates them;
    # rment-plugin 0.3.x stopped its prefixes at 4 and kept 8 of them.
    data, bad, settings = _grid_adversary(103, 8)
    everyone = np.ones(data.n_demos, dtype=bool)
    contradicted = most_contradicted(data, everyone, settings.fit, seed=103)
    assert bad[contradicted[:8]].all()
    for size in (1, 2, 4):
        second = two_groups(data, everyone, contradicted[:size], settings.fit).second
        assert 0 < (second & bad).sum() < 8
    result = crossfit_trust(data, settings, seed=103)
    np.testing.assert_array_equal(result.trusted, ~bad)
    assert result.split_dropped == 8


def test_the_split_starts_are_contradicted_singles_and_prefixes_then_worst_explained() -> None:
    adversary = EXPERT[:, ::-1]
    data = _demos([(EXPERT, np.zeros(2), 9, 30), (adversary, np.array([1.0, 1.0]), 3, 30)], 4)
    members = np.ones(12, dtype=bool)
    contradicted = most_contradicted(data, members, FitSettings(), seed=0).tolist()
    worst = worst_explained(data, members, FitSettings()).tolist()
    singles = [[d] for d in contradicted[:3]]
    prefixes = [contradicted[:1], contradicted[:2], contradicted[:4]]
    expected: list[list[int]] = []
    for group in singles + prefixes + [[d] for d in worst[:3]]:
        if sorted(group) not in expected:
            expected.append(sorted(group))
    starts = split_starts(data, members, FitSettings(), 3, seed=0)
    assert [start.tolist() for start in starts] == expected
    # Every prefix is strictly smaller than half the members (the largest
    # group the rule may drop): 4 members allow a prefix of 1 only.
    few = split_starts(data, np.arange(12) < 4, FitSettings(), 3, seed=0)
    assert max(len(start) for start in few) == 1


@pytest.mark.parametrize(("n_members", "largest"), [(16, 4), (17, 8), (40, 8)])
def test_the_prefixes_grow_to_the_largest_power_of_two_below_half_and_at_most_8(
    n_members: int, largest: int
) -> None:
    adversary = EXPERT[:, ::-1]
    data = _demos([(EXPERT, np.zeros(2), 30, 10), (adversary, np.array([1.0, 1.0]), 10, 10)], 6)
    members = np.arange(data.n_demos) < n_members
    contradicted = most_contradicted(data, members, FitSettings(), seed=0)
    starts = split_starts(data, members, FitSettings(), 3, seed=0)
    assert max(len(start) for start in starts) == largest
    assert np.sort(contradicted[:largest]).tolist() in [start.tolist() for start in starts]


def test_at_most_rank_voters_single_demonstration_policies_are_fitted() -> None:
    from rment_plugin.crossfit import Tally
    from rment_plugin.trust import RANK_VOTERS

    data = _demos([(EXPERT, np.zeros(2), RANK_VOTERS + 8, 5)], seed=5)
    members = np.ones(data.n_demos, dtype=bool)
    tally = Tally()
    order = most_contradicted(data, members, FitSettings(), seed=0, tally=tally)
    assert tally.fits == RANK_VOTERS
    assert sorted(order.tolist()) == list(range(data.n_demos))
    again = most_contradicted(data, members, FitSettings(), seed=0)
    np.testing.assert_array_equal(order, again)
