"""Choosing ``M`` from the data in-sample: RM-ENT's ``trust = "in-sample"`` rule.

This was the first automatic rule and is kept as an option; the default,
``trust = "crossfit"`` (:mod:`rment_plugin.trust`), scores each
demonstration by a policy it did not help fit (which removes the "features
that memorize" failure mode below) and splits off a coherent wrong group
(the "coherent wrong policy" mode, where the split finds it).

The paper needs ``M``, "the minimum number of demonstrations we can trust",
from the user, who rarely knows it. ``M = "auto"`` replaces that guess by a
likelihood criterion with the same max-ent reading as the rest of RM-ENT.

The rule
--------
Explain every demonstration by one of two models: the learned log-linear
policy ``pi_Λ`` (trusted demonstrations) or the maximum-entropy policy, the
uniform ``1 / |A|`` over actions (untrusted ones: a demonstration that
carries no information about the task is best described by the policy that
assumes none). With RM-ENT's per-demonstration scores ``c_d`` (average
log-likelihood per step), the uniform policy scores exactly ``−log |A|``, and
the rule picks the trusted set and ``Λ`` that maximize the total gain over it:

    max_{Λ, S ≠ ∅}  Σ_{d in S} [c_d(Λ) + log |A|]  −  |S| (l2 / 2) ||Λ||².

For a fixed ``|S| = M`` this is exactly the paper's problem scaled by ``M``
(the L2 term included), so the rule is the paper's problem with ``M`` chosen
by maximizing ``M · (log |A| − J*(M))``, ``J*(M)`` its optimal value: the
profile likelihood of ``M``. For fixed ``Λ`` the best set keeps each
demonstration whose gain ``c_d + log |A| − (l2 / 2) ||Λ||²`` is positive, so
the same alternation as for a fixed ``M`` applies, with this threshold as the
``w``-step (:class:`BeatsUniform`), the same restarts, and exact enumeration of
all ``2^D − 1`` non-empty subsets when there are at most ``exact_limit``.

In words: a demonstration is trusted when the policy learned from the
trusted demonstrations predicts its actions better than chance. The final
``M`` is the size of that set.

The larger coherent group
-------------------------
Two coherent groups, the expert's demonstrations and a consistent wrong
policy's, are each a fixed point of the alternation: each group's own policy
predicts it above chance and the other group below. The total gain prefers
the more predictable group, whatever its size, and a wrong policy is often
the more predictable one (a mirrored expert rolled out on Pendulum saturates
the torque and hangs the pendulum still, which the Gaussian explains at
about 0.9 nats per step above chance against the swing-up's 0.1). So when
the best set trusts fewer demonstrations than it drops, the rule looks for a
larger group among the dropped ones: it is solved on them alone, the
alternation on every demonstration is resumed from that set, and an end
point trusting more demonstrations than the incumbent replaces it; then the
demonstrations not yet in a group are tried the same way while they
outnumber the trusted ones (:func:`solve_auto`). This assumes what the
benchmark's levels and any robust estimator assume, that wrong
demonstrations are fewer than the clean ones; it never fires when the rule
already trusts at least half of them, and it cannot choose between two
groups of equal size. The cross-fitted rule has the same guard for a
dropped majority and splits the trusted set to keep the larger of two groups
(:mod:`rment_plugin.trust`).

Why it separates the usual corruptions
--------------------------------------
Under a policy fitted to clean demonstrations, a demonstration whose actions
are uniformly random (random-policy rollouts, random labels) scores in
expectation ``−log |A| − KL(U ‖ pi_Λ) <= −log |A|``: below the threshold by
the policy's confidence. Action-flipped demonstrations take the actions the
policy considers least likely and score far below it. Clean demonstrations
score well above it whenever the expert is predictable from the features.
No majority of clean demonstrations is assumed: the random ones are
rejected even when they outnumber the clean ones.

Failure modes
-------------
* Consistent corruptions as numerous as the clean demonstrations. Flipped
  demonstrations are explained by the flipped policy as well as the clean
  ones by the expert's, and pooling the two groups explains neither, so the
  rule keeps one group: the larger, and at exactly 50% whichever fits
  marginally better. No likelihood criterion can tell the groups apart then;
  the result is the expert or the anti-expert. The harness's action-flip
  at k = 10 relabels exactly the 10 clean demonstrations, so the two groups
  mirror each other and their objectives are equal up to round-off: over
  seeds 0-4 (``benchmarks/rment_robustness.py``) the rule kept one whole
  group (M = 10) every time, the flipped one in 8 of the 10 (env, seed) pairs.
* A coherent wrong policy rolled out in the environment (the harness's
  ``structured-adversary``). Its demonstrations agree with each other and
  visit states of their own, where the fitted policy learns their actions,
  so they beat chance and are trusted. On the paper leaderboard as it was
  when this rule was the default (``leaderboards/paper/`` at commit 6f69b3a,
  5 seeds) this cost ``M = "auto"`` most of its
  return in MountainCar and Acrobot (robustness 0.59 and 0.44), while the
  paper's problem with ``M = 10`` given drops them and keeps the expert's
  return (0.98 and 0.99): pooling them with the clean demonstrations costs
  likelihood where the two groups meet, which a fixed ``M`` sees and the
  beat-chance test does not. The larger-group step fires only when the
  trusted set is the smaller one, so it cannot drop an adversary trusted
  beside the clean demonstrations. Give ``M`` when such corruption is expected.
* Features that memorize. With one feature per state (the grid world's
  one-hot map), a random walk's actions at states nobody else visits are fit
  exactly, so it beats chance in-sample. Give ``M`` explicitly, or use
  features that generalize across states. Milder, the same happens with
  very local features: on MountainCar's 15 x 15 RBF grid two flipped
  demonstrations can outvote the one clean demonstration of a region, which
  is why the learner chooses weights with a coarser map
  (``FeatureMap.coarsened``) and a larger L2 than it imitates with.
* Nearly random experts. When the expert's own actions are close to uniform
  given the features (too coarse features, a very stochastic expert),
  clean demonstrations barely beat chance and some may be dropped.
* Mildly wrong demonstrations (a few noisy steps) still beat chance and are
  kept: they carry information about the task. This is by design.

Continuous actions
------------------
With ``Box`` actions (:mod:`rment_plugin.gaussian`) the chance policy is the
maximum-entropy policy on the action box, the uniform density, which scores
``−Σ_j log(high_j − low_j)`` per step; ``c_d`` is a log-density on the box, so
the comparison is in the same units. What it implies:

* Uniform actions (random labels, random-policy rollouts) cannot beat chance
  on their own: the best Gaussian for a uniform interval (variance
  ``range² / 12``) scores ``½ log(π e / 6) ≈ 0.18`` nats per action dimension
  *below* the uniform density. Scored under a policy fitted to an expert,
  they fall far below it (the Gaussian's log-density is quadratic in the
  error). The margin in-sample is thin, though: with many features and short
  rollouts a policy can explain a random demonstration's actions by its
  states and lift it above chance (the "features that memorize" mode).
* Any nearly deterministic wrong policy beats chance by far: the uniform
  density is a weak reference for a Gaussian that the covariance floor lets
  reach ``≈ 4.4`` nats per dimension above it. A mirrored expert rolled out
  in the environment (structured-adversary) or a constant action are
  trusted unless a fit shared with the clean demonstrations explains them
  worse than chance. On Pendulum the mirrored expert is the better-explained
  group: it leaves the pendulum hanging at nearly saturated torque, which
  the Gaussian explains better than the expert's swing-up, so the search
  trusts it *instead of* the expert, and so does the paper's problem with
  ``M`` given, which has no larger-group step; here that step brings the
  expert back while the adversary's rollouts are the fewer (measured on
  development seeds: rment_plugin/README.md).
  Kept *beside* the expert (MountainCarContinuous, Hopper with few rollouts)
  it is not second-guessed.
  Mirrored labels on the expert's states (action-flip) are a separate,
  equally coherent linear policy: the rule keeps the larger group because
  pooling both blurs the covariance, and at 50% it cannot tell the groups
  apart.
* The chance level depends on the declared box: a box much wider than the
  expert's actions lowers it, so more demonstrations beat it.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from rment_plugin.data import StackedDemos
from rment_plugin.likelihood import InnerFit
from rment_plugin.model import MAX_ENT, PolicyModel
from rment_plugin.solver import Search, SearchSettings, Solution


@dataclass(frozen=True)
class BeatsUniform:
    """The ``w``-step of the automatic rule: keep what the policy predicts better than chance.

    Attributes:
        baseline: Minus the chance policy's score: ``log |A|`` for discrete
            actions, ``log vol(box)`` for ``Box`` actions.
        l2: The inner problem's L2 strength (each trusted demonstration pays its share).
        model: The policy model, which says what the L2 term is.

    """

    baseline: float
    l2: float
    model: PolicyModel = MAX_ENT

    def select(self, scores: np.ndarray, params: Any) -> np.ndarray:
        """Keep each positive gain; if none is positive, the single best demonstration."""
        gain = scores + self.baseline - self.model.penalty(params, self.l2)
        keep = gain > 0
        if not keep.any():
            keep[int(np.argmax(scores))] = True
        return keep.astype(np.float64)

    def objective(self, weights: np.ndarray, fit: InnerFit) -> float:
        """Minus the total gain: ``M · (J(Λ, w) − log |A|)``."""
        mass = float(weights.sum())
        return mass * (fit.value - self.baseline)

    def pooled(self, n_demos: int) -> np.ndarray:
        """Every demonstration trusted."""
        return np.ones(n_demos)

    def n_vertices(self, n_demos: int) -> int:
        """Every non-empty subset."""
        return 2**n_demos - 1

    def neighbours(self, weights: np.ndarray) -> list[np.ndarray]:
        """None: the restarts and the exchange pass deal with this step's local optima."""
        return []

    def swaps(self, weights: np.ndarray, scores: np.ndarray) -> Iterator[np.ndarray]:
        """Add or drop one demonstration (never all): this step's one-move neighbourhood."""
        order = np.argsort(np.where(weights > 0, scores, -scores), kind="stable")
        for d in order:
            toggled = weights.copy()
            toggled[d] = 1.0 - toggled[d]
            if toggled.any():
                yield toggled

    def vertices(self, n_demos: int) -> Iterator[np.ndarray]:
        """Non-empty subsets by size, then lexicographically."""
        for size in range(1, n_demos + 1):
            for subset in itertools.combinations(range(n_demos), size):
                weights = np.zeros(n_demos)
                weights[list(subset)] = 1.0
                yield weights


def solve_auto(
    data: StackedDemos,
    settings: SearchSettings,
    *,
    seed: int = 0,
    model: PolicyModel = MAX_ENT,
) -> Solution:
    """Choose the trusted set, and so ``M``, by the rule of this module.

    The search's best set is replaced by a larger coherent group when one
    exists among the demonstrations it drops (the module docstring's "The
    larger coherent group"): while the dropped demonstrations not yet tried
    outnumber the trusted ones, the rule is solved on them alone and the
    alternation on every demonstration resumed from its set; an end point
    that trusts more demonstrations than the incumbent replaces it.

    Args:
        data: The stacked demonstrations.
        settings: Numerical settings of the search.
        seed: Seed of the choice of starts.
        model: The policy model; its chance level is the threshold.

    Returns:
        The solution; its weights are 0 or 1 and ``Solution.mass`` is the chosen ``M``.
        ``Solution.groups`` holds the sizes of the end points reached from the other groups.

    """
    step = BeatsUniform(baseline=-model.chance(data), l2=settings.l2, model=model)
    search = Search(data, step, settings, seed, model)
    best = search.run()
    untried = best.weights <= 0
    groups: list[int] = []
    while untried.sum() > np.count_nonzero(best.weights):
        group = Search(data.subset(untried), step, settings, seed, model).run()
        start = np.zeros(data.n_demos)
        start[untried] = group.weights
        candidate = search.resume(start)
        groups.append(int(np.count_nonzero(candidate.weights)))
        if groups[-1] > np.count_nonzero(best.weights):
            best = candidate
        untried &= start <= 0
    return dataclasses.replace(best, groups=tuple(groups))
