"""The interface every imitation learner implements.

A learner is registered in the entry-point group ``harness.learners`` as a
subclass of :class:`Learner`. The harness constructs it with its options,
calls :meth:`Learner.fit` once per benchmark job and evaluates the returned
policy in the environment (:func:`harness.evaluation.evaluate`: the episodes
stable-baselines3's ``evaluate_policy`` would run).

Implementing a learner takes three things::

    @dataclass(frozen=True)
    class MyOptions:
        lr: float = 1e-3          # every hyperparameter: a documented field

    class MyLearner(Learner):
        \"\"\"One line that `harness list` shows.\"\"\"

        Options = MyOptions

        def _fit(self, demos, task, *, seed):
            ...                   # train, using at most task.env_step_budget steps
            return FitResult(policy=my_policy, env_steps=steps_used)

and one line in the plugin's ``pyproject.toml``::

    [project.entry-points."harness.learners"]
    mine = "my_package.module:MyLearner"
"""

from __future__ import annotations

import abc
import random
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from harness.options import NoOptions, build_options
from harness.policy import Policy
from harness.task import Task

if TYPE_CHECKING:  # imitation imports torch; keep `import harness` light.
    from imitation.data.types import Trajectory


@dataclass(frozen=True)
class FitResult:
    """What a learner returns.

    Attributes:
        policy: The learned policy (see :class:`harness.policy.Policy`).
        env_steps: Environment steps the learner used while fitting (0 for
            learners that only read the demonstrations).
        weights: For learners that weight demonstrations: shape ``(D,)``, one
            weight in ``[0, 1]`` per demonstration in the order given, as the
            learner reports them (RM-ENT reports ``w_d / M``). ``None`` otherwise.
        diagnostics: Learner-specific, JSON-serializable facts about the fit
            (objective values, iterations, per-demonstration scores).
        fit_seconds: Wall time of the fit; :meth:`Learner.fit` measures and sets
            it, so a learner's ``_fit`` leaves the default.

    """

    policy: Policy
    env_steps: int = 0
    weights: np.ndarray | None = None
    diagnostics: Mapping[str, Any] = field(default_factory=dict)
    fit_seconds: float = 0.0


class Learner(abc.ABC):
    """An imitation learner: demonstrations and a task in, a policy out.

    Contract for implementers (a third party needs nothing else):

    * Subclass and set ``Options`` to a frozen dataclass whose fields (all with
      defaults) are the hyperparameters. ``Learner(options)`` accepts an
      instance of it, or a mapping of overrides whose string values are
      converted to the field types (``--opt lr=1e-3`` on the command line).
    * Implement :meth:`_fit`. It receives the demonstrations as imitation
      ``Trajectory`` objects (observations ``(T + 1, *obs_shape)``, actions
      ``(T, *act_shape)``), never their ground-truth labels; the :class:`Task`
      (spaces, horizon, a default feature map, ``make_env`` and the budget of
      environment steps for learners that interact); and an integer seed.
      It returns a :class:`FitResult`.
    * The same seed must give the same result: derive every random number
      from ``seed`` (:meth:`fit` also seeds Python's, NumPy's and torch's
      global generators from it, and sets torch to ``torch_threads`` threads).
    * A stochastic policy samples from a generator seeded at fit time.
    * Interactive learners count the environment steps they take and stop
      within ``task.env_step_budget``.

    The first line of the class docstring is the description ``harness list`` shows.
    """

    Options: ClassVar[type] = NoOptions
    #: Torch intra-op threads while fitting; 1 lets a sweep run one job per core.
    torch_threads: ClassVar[int] = 1

    def __init__(self, options: Any = None) -> None:
        if options is None or isinstance(options, Mapping):
            options = build_options(self.Options, options, owner=f"learner {type(self).__name__}")
        elif not isinstance(options, self.Options):
            raise TypeError(
                f"{type(self).__name__} takes options of type {self.Options.__name__}, "
                f"got {type(options).__name__}."
            )
        self.options = options

    @classmethod
    def description(cls) -> str:
        """Return the first line of the class docstring."""
        doc = (cls.__doc__ or "").strip()
        return doc.splitlines()[0] if doc else ""

    def fit(self, demos: Sequence[Trajectory], task: Task, *, seed: int) -> FitResult:
        """Fit to ``demos`` and return the policy, timed and checked.

        Args:
            demos: The demonstrations, in dataset order.
            task: What the learner may know about the environment.
            seed: Seed of every random choice the fit makes.

        Raises:
            ValueError: ``demos`` is empty, or the learner returned weights of
                the wrong shape or outside ``[0, 1]``.

        """
        if len(demos) == 0:
            raise ValueError(f"{type(self).__name__}.fit needs at least one demonstration.")
        _seed_global_generators(seed, self.torch_threads)
        start = time.perf_counter()
        result = self._fit(demos, task, seed=seed)
        elapsed = time.perf_counter() - start
        if result.weights is not None:
            weights = np.asarray(result.weights, dtype=np.float64)
            if weights.shape != (len(demos),):
                raise ValueError(
                    f"{type(self).__name__} returned weights of shape {weights.shape}; "
                    f"expected ({len(demos)},), one per demonstration."
                )
            if (
                not np.all(np.isfinite(weights))
                or weights.min() < -1e-9
                or weights.max() > 1 + 1e-9
            ):
                raise ValueError(
                    f"{type(self).__name__} returned weights outside [0, 1]: {weights}."
                )
            result = replace(result, weights=weights)
        return replace(result, fit_seconds=elapsed)

    @abc.abstractmethod
    def _fit(self, demos: Sequence[Trajectory], task: Task, *, seed: int) -> FitResult:
        """Fit the learner; see the class docstring for the contract."""


def _seed_global_generators(seed: int, torch_threads: int) -> None:
    import torch

    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)
    torch.set_num_threads(torch_threads)


def validate_learner(obj: Any) -> None:
    """Registry check: an entry point of ``harness.learners`` is a Learner subclass."""
    if not (isinstance(obj, type) and issubclass(obj, Learner)):
        raise TypeError(f"expected a subclass of harness.Learner, got {obj!r}")
