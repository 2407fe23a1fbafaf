"""RM-ENT's options: the hyperparameters a user sets, checked on construction.

Every field is settable with ``--opt name=value`` except the feature maps,
which are Python objects; each method turns the options into the settings
of one part of the fit (the weight search, the cross-fitted trust rule, the
trusted mass ``M``).
"""

from __future__ import annotations

from dataclasses import dataclass

from harness.features import FeatureMap
from harness.options import OptionError
from rment_plugin.choice import CHOICES
from rment_plugin.crossfit import LENGTH_RULES, FitSettings
from rment_plugin.gaussian import BOUND_RULES, DEFAULT_FLOOR
from rment_plugin.model import MAX_ENT, PolicyModel
from rment_plugin.solver import SearchSettings
from rment_plugin.trust import SPLIT_TESTS, TrustSettings

#: The values of the ``trust`` option.
TRUST_RULES = ("auto", "crossfit", "in-sample")


@dataclass(frozen=True)
class RMENTOptions:
    """Hyperparameters of RM-ENT.

    Attributes:
        M: How many demonstrations to trust: a count (an int ``>= 1``), a
            fraction of the demonstrations (a float in ``(0, 1]``; ``M``
            need not come out whole, the marginal demonstration then gets a
            fractional weight), or ``"auto"`` to choose it from the data
            (by the rule ``trust`` names).
        l2: L2 penalty ``(l2 / 2) ||λ||²`` of the final policy, fitted to the
            chosen weights; keeps the parameters finite when a demonstration
            is perfectly separable. Larger values fit faster but blur the
            policy: on MountainCar 1e-4 loses up to 11% of the expert's
            normalized return that 1e-5 keeps.
        select_l2: L2 penalty of the fits that choose the weights. Choosing
            needs a smoother policy than imitating: a nearly unregularized one
            can fit a wrong demonstration in the states only it visits
            (on MountainCar, 5 of 6 flipped demonstrations beat chance with
            1e-5), while a smoother one has to agree with the majority there.
        restarts: Most single-demonstration starts of the alternation (every
            demonstration is a start up to this many; a seeded sample beyond,
            so the fit time stays linear in the data). Each start is screened
            with cheap loose fits first, and the best end point is followed by
            the exchange pass (:mod:`rment_plugin.solver`).
        exact_limit: Enumerate every candidate weight vertex (exact global
            optimum) when there are at most this many.
        tol: L-BFGS tolerance on the relative decrease and the gradient.
        max_iter: Most L-BFGS iterations per inner fit.
        max_rounds: Most alternation rounds per start.
        trust: How ``M = "auto"`` decides: ``"crossfit"`` (each
            demonstration judged by a policy it did not help fit, and the
            largest coherent group kept; :mod:`rment_plugin.trust`),
            ``"in-sample"`` (the first implementation's rule,
            :mod:`rment_plugin.auto_m`) or ``"auto"`` (the default: the one
            measured better for the action space, ``"crossfit"`` for
            discrete actions and ``"in-sample"`` for ``Box`` ones, where on
            the development seeds 100-101 the cross-fitted rule dropped clean
            Pendulum demonstrations, 4 of 20 at k = 4 flipped, normalized
            0.72 against 0.97). Ignored when ``M`` is given.
        feature_choice: ``"auto"`` (the candidate map with the best held-out
            likelihood on the trusted demonstrations,
            :mod:`rment_plugin.choice`; with ``Box`` actions each candidate is
            scored as the final policy is fitted, kernels ``widen`` times
            wider and L2 ``l2``, by the median over demonstrations,
            ``choice.BOX_STATISTIC``: rment_plugin/README.md), ``"task"`` (the
            task's default map) or ``"linear"`` (the standardized observation
            with a bias).
        length: How a demonstration's length enters ``M = "auto"`` with
            ``trust = "crossfit"``: ``"total"`` (every transition weighs the
            same, and trust needs ``evidence`` nats in total) or ``"average"``
            (the paper's per-demonstration average).
        folds: Folds of the cross-fitted scores (whole demonstrations).
        evidence: Held-out nats above chance a demonstration needs in total
            to be trusted (``trust = "crossfit"``, ``length = "total"``).
        split: Look for a second coherent group among the trusted
            demonstrations and keep the larger (``trust = "crossfit"``).
        split_test: How a split is accepted: ``"contradiction"`` (the larger
            group's policy predicts the smaller group worse than chance),
            ``"heldout"`` (two groups explain the data better held out than
            one) or ``"either"``; :mod:`rment_plugin.trust`.
        split_starts: EM starts taken from each of the trust rule's two rankings.
        split_evidence: Nats per step, on the smaller group, of evidence a
            split needs under ``split_test``.
        features: State feature map ``phi`` of the policy (unfitted); ``None``
            uses ``feature_choice``. Settable from Python, not from ``--opt``.
        select_features: Feature map of the fits that choose the weights when
            ``M`` is given or ``trust = "in-sample"``; ``None`` uses the
            policy map's ``coarsened()`` (for the same reason as
            ``select_l2``: with the 15 x 15 RBF grid a pair of flipped
            MountainCar demonstrations can outvote one clean one locally; with
            the 7 x 7 grid they cannot). Settable from Python only.
        bounds: ``Box`` actions only: how the Gaussian policy meets the
            action bounds, ``"clip"`` (clip at evaluation) or ``"squash"``
            (a tanh-squashed Gaussian; :mod:`rment_plugin.gaussian`).
        floor: ``Box`` actions only: the covariance floor ``σ_min`` in
            normalized action units (1% of the half-range by default; the
            likelihood is unbounded without it).
        widen: ``Box`` actions only: the candidate maps are compared, and
            the policy fitted, with kernels this many times wider
            (:meth:`harness.features.FeatureMap.widened`; 1 keeps them; a map
            given as ``features`` is used as given). Trust is still decided
            with the task's own map. A policy fitted
            to ten demonstrations meets states they never visited, where a
            narrow kernel falls back to the constant: on the development
            seeds 100-112 (``benchmarks/results/rment-dev-choices/``, 10 clean,
            ``M = 10``) Pendulum's greedy episodes that end below the random
            policy's mean go from 40 of 650 to none with twice the Fourier
            bandwidth (mean normalized 0.90 to 0.985; 4 times: 0.94). Neither
            of the data-only ways to get there works: the held-out
            likelihood prefers the narrow map on Pendulum (so it cannot
            choose the width), and trust decided with the wider map drops
            clean Pendulum demonstrations (39 of 50 kept).

    """

    M: int | float | str = "auto"
    l2: float = 1e-5
    select_l2: float = 1e-3
    restarts: int = 20
    exact_limit: int = 512
    tol: float = 1e-8
    max_iter: int = 1000
    max_rounds: int = 50
    trust: str = "auto"
    feature_choice: str = "auto"
    length: str = "total"
    folds: int = 5
    evidence: float = 0.0
    split: bool = True
    split_test: str = "either"
    split_evidence: float = 0.1
    split_starts: int = 3
    features: FeatureMap | None = None
    select_features: FeatureMap | None = None
    bounds: str = "clip"
    floor: float = DEFAULT_FLOOR
    widen: float = 2.0

    def __post_init__(self) -> None:
        m = self.M
        if isinstance(m, str):
            if m != "auto":
                raise OptionError(_m_message(m))
        elif isinstance(m, bool) or not isinstance(m, int | float):
            raise OptionError(_m_message(m))
        elif isinstance(m, int) and m < 1:
            raise OptionError(_m_message(m))
        elif isinstance(m, float) and not 0.0 < m <= 1.0:
            raise OptionError(_m_message(m) + " A count must be given as an integer.")
        for name in ("l2", "select_l2"):
            if getattr(self, name) <= 0:
                raise OptionError(
                    f"RM-ENT option '{name}' must be positive, got {getattr(self, name)}."
                )
        if self.restarts < 0 or self.exact_limit < 0:
            raise OptionError("RM-ENT options 'restarts' and 'exact_limit' must be >= 0.")
        if self.tol <= 0 or self.max_iter < 1 or self.max_rounds < 1:
            raise OptionError(
                "RM-ENT options 'tol' must be positive and 'max_iter', 'max_rounds' >= 1."
            )
        for name, allowed in (
            ("trust", TRUST_RULES),
            ("feature_choice", CHOICES),
            ("length", LENGTH_RULES),
            ("bounds", BOUND_RULES),
            ("split_test", SPLIT_TESTS),
        ):
            if getattr(self, name) not in allowed:
                raise OptionError(
                    f"RM-ENT option '{name}' must be one of {', '.join(allowed)}; "
                    f"got {getattr(self, name)!r}."
                )
        if self.folds < 2:
            raise OptionError(f"RM-ENT option 'folds' must be >= 2, got {self.folds}.")
        if self.split_starts < 1:
            raise OptionError(
                f"RM-ENT option 'split_starts' must be >= 1, got {self.split_starts}."
            )
        if not self.widen > 0:
            raise OptionError(f"RM-ENT option 'widen' must be positive, got {self.widen}.")
        if not 0.0 < self.floor < 1.0:
            raise OptionError(f"RM-ENT option 'floor' must lie in (0, 1), got {self.floor}.")

    def trust_rule(self, box: bool) -> str:
        """The rule of ``M = "auto"``: ``trust``, with ``"auto"`` resolved for the action space."""
        if self.trust != "auto":
            return self.trust
        return "in-sample" if box else "crossfit"

    def search_settings(self) -> SearchSettings:
        """The weight search's settings: the selection fit's ``select_l2`` and the limits."""
        return SearchSettings(
            l2=self.select_l2,
            tol=self.tol,
            max_iter=self.max_iter,
            max_rounds=self.max_rounds,
            restarts=self.restarts,
            exact_limit=self.exact_limit,
        )

    def trust_settings(self, model: PolicyModel = MAX_ENT) -> TrustSettings:
        """The cross-fitted trust rule's settings for ``model`` (the discrete one by default)."""
        return TrustSettings(
            fit=FitSettings(l2=self.select_l2, length=self.length, folds=self.folds, model=model),
            evidence=self.evidence,
            split=self.split,
            split_test=self.split_test,
            split_evidence=self.split_evidence,
            split_starts=self.split_starts,
        )

    def trusted_mass(self, n_demos: int) -> float | None:
        """Return ``M`` for ``n_demos`` demonstrations, ``None`` when it is chosen automatically.

        Raises:
            ValueError: A count larger than the number of demonstrations.

        """
        if self.M == "auto":
            return None
        if isinstance(self.M, int):
            if self.M > n_demos:
                raise ValueError(
                    f"RM-ENT option M={self.M} exceeds the {n_demos} demonstrations given."
                )
            return float(self.M)
        return float(self.M) * n_demos


def _m_message(value: object) -> str:
    return (
        "RM-ENT option 'M' must be a count (an integer >= 1), a fraction in (0, 1] "
        f"or 'auto'; got {value!r}."
    )
