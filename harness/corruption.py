"""The interface of a corruption: a way to make some demonstrations wrong, with ground truth.

:meth:`Corruption.apply` holds the mechanics every corruption shares, so a
corruption only says how it makes wrong demonstrations (:meth:`Corruption._corrupt`):

* **Add** (default): ``count`` corrupted demonstrations are appended to the
  given ones. A corruption that relabels expert states gets fresh expert
  rollouts, seeded apart from the clean demonstrations, so a clean and a
  corrupted demonstration are never the same episode.
* **Replace**: ``count`` of the given clean demonstrations, chosen with the
  seed, are corrupted in place (their positions keep their order).
* The input is never mutated; the result is a new :class:`Demonstrations`
  whose ``corrupted`` labels are the ground truth, whose ``sources`` name the
  corruption, whose ``seed`` is the corruption's seed, whose ``corruptions``
  end with a :class:`~harness.dataset.CorruptionRecord` of this corruption
  (its name, options, count, mode, seed, the indices it corrupted and, for a
  relabeling corruption, the share of actions it changed in each), whose
  ``episode_seeds`` stay aligned with the trajectories and whose
  ``clean_seed`` is the clean dataset's seed.
* A corruption that relabels must change at least one action of every
  demonstration it labels as corrupted; :meth:`apply` checks it, so the labels
  are exact.
* The environment decides how a corruption applies to its demonstrations
  (:meth:`harness.envs.spec.EnvSpec.corrupt`): a single-agent spec calls
  :meth:`Corruption.apply_to_trajectories`, a multi-agent spec applies it to
  whole joint demonstrations.
"""

from __future__ import annotations

import abc
import copy
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from harness.dataset import CorruptionRecord, Demonstrations
from harness.options import NoOptions, build_options, options_as_dict
from harness.seeding import derive_seed

if TYPE_CHECKING:  # imitation imports torch; keep `import harness` light.
    from imitation.data.types import TrajectoryWithRew

    from harness.envs.spec import EnvSpec


@dataclass(frozen=True)
class Corrupted:
    """What :meth:`Corruption._corrupt` returns.

    Attributes:
        trajectories: The ``count`` corrupted demonstrations, in order.
        episode_seeds: Per trajectory, the reset seed that replays its states
            (``None`` where unknown); ``None`` for a corruption that relabels,
            whose trajectories keep the seeds of the ones they relabel.

    """

    trajectories: tuple[TrajectoryWithRew, ...]
    episode_seeds: tuple[int | None, ...] | None = None


class Corruption(abc.ABC):
    """Makes ``count`` corrupted demonstrations and labels them.

    Registered in the entry-point group ``harness.corruptions`` as a subclass.
    Like a learner, it declares its options as a frozen dataclass ``Options``.
    The first line of the class docstring is what ``harness list`` shows.

    Contract for implementers: set ``name`` (the registry name, written to
    ``sources``), set ``relabels`` and implement :meth:`_corrupt`; :meth:`apply`
    does the rest (see the module docstring).
    """

    Options: ClassVar[type] = NoOptions
    #: Registry name; the ``sources`` entry of the demonstrations it makes.
    name: ClassVar[str] = ""
    #: True if it relabels expert states (then it gets expert demonstrations to
    #: corrupt in add mode, and must change each one); False if it makes its
    #: own rollouts.
    relabels: ClassVar[bool] = True

    def __init__(self, options: Any = None) -> None:
        if not isinstance(options, self.Options):
            options = build_options(self.Options, options, owner=f"corruption '{self.label}'")
        self.options = options

    @classmethod
    def description(cls) -> str:
        """Return the first line of the class docstring."""
        doc = (cls.__doc__ or "").strip()
        return doc.splitlines()[0] if doc else ""

    @property
    def label(self) -> str:
        """The name written to ``sources``: :attr:`name`, else the class name."""
        return self.name or type(self).__name__

    def apply(
        self, demos: Demonstrations, spec: EnvSpec, count: int, *, seed: int, replace: bool = False
    ) -> Demonstrations:
        """Return a new dataset with ``count`` corrupted demonstrations.

        Args:
            demos: The clean dataset; never mutated.
            spec: The environment the demonstrations come from.
            count: How many corrupted demonstrations the result holds.
            seed: Seed of every random choice (non-negative).
            replace: Corrupt ``count`` of the given demonstrations instead of
                adding ``count`` new ones.

        Returns:
            The dataset with ``corrupted`` marking exactly the corrupted demonstrations.

        Raises:
            ValueError: ``demos`` is of another environment, ``count`` or
                ``seed`` is invalid, replace mode asks for more demonstrations
                than there are clean ones, or a relabeling corruption left a
                demonstration unchanged.

        """
        return spec.corrupt(self, demos, count, seed=seed, replace=replace)

    def apply_to_trajectories(
        self, demos: Demonstrations, spec: EnvSpec, count: int, *, seed: int, replace: bool = False
    ) -> Demonstrations:
        """Apply the corruption to single-agent trajectories (what :meth:`apply` does by default).

        The arguments, result and errors are :meth:`apply`'s.
        """
        _check_arguments(demos, spec, count, seed, replace)
        targets, originals, original_seeds = self._originals(demos, spec, count, seed, replace)
        made = self._corrupt(spec, originals, count, seed=derive_seed(seed, self.label))
        if len(made.trajectories) != count:
            raise RuntimeError(
                f"Corruption '{self.label}' made {len(made.trajectories)} demonstrations, "
                f"but was asked for {count}."
            )
        changed = None
        if self.relabels:
            changed = [
                _changed_fraction(self.label, before, after, target)
                for before, after, target in zip(originals, made.trajectories, targets, strict=True)
            ]
        record = CorruptionRecord(
            name=self.label,
            options=options_as_dict(self.options),
            count=count,
            replace=replace,
            seed=seed,
            indices=tuple(targets),
            changed_fraction=None if changed is None else tuple(changed),
        )
        new_seeds = original_seeds if made.episode_seeds is None else list(made.episode_seeds)
        return _merge(demos, spec, seed, self.label, targets, made.trajectories, new_seeds, record)

    def _originals(
        self, demos: Demonstrations, spec: EnvSpec, count: int, seed: int, replace: bool
    ) -> tuple[list[int], tuple[TrajectoryWithRew, ...], list[int | None]]:
        """Return the positions to corrupt, what is there to corrupt, and its episode seeds."""
        if replace:
            clean = np.flatnonzero(~demos.corrupted)
            rng = np.random.default_rng(derive_seed(seed, "targets"))
            targets = sorted(int(i) for i in rng.choice(clean, size=count, replace=False))
            seeds = demos.aligned_episode_seeds()
            return (
                targets,
                tuple(demos.trajectories[i] for i in targets),
                [seeds[i] for i in targets],
            )
        targets = list(range(len(demos), len(demos) + count))
        if not (self.relabels and count):
            return targets, (), [None] * count
        # Independent of the corruption's name: every relabeling corruption
        # of one seed relabels the same expert states.
        expert = self._expert_demos(spec, count, seed=derive_seed(seed, "expert-states"))
        _check_disjoint(demos, expert)
        return targets, expert.trajectories, expert.aligned_episode_seeds()

    def _expert_demos(self, spec: EnvSpec, count: int, *, seed: int) -> Demonstrations:
        """Return ``count`` fresh expert demonstrations to relabel in add mode."""
        return spec.generate(count, seed=seed)

    @abc.abstractmethod
    def _corrupt(
        self,
        spec: EnvSpec,
        originals: Sequence[TrajectoryWithRew],
        count: int,
        *,
        seed: int,
    ) -> Corrupted:
        """Make ``count`` corrupted demonstrations.

        Args:
            spec: The environment.
            originals: For a relabeling corruption, the ``count`` expert
                demonstrations to corrupt (fresh ones in add mode, the chosen
                given ones in replace mode); to be copied, never mutated. For a
                corruption that makes its own rollouts, the given ones it
                replaces in replace mode and empty in add mode.
            count: How many to make.
            seed: Seed of every random choice, derived from :meth:`apply`'s
                seed and the corruption's name.

        """


def _merge(
    demos: Demonstrations,
    spec: EnvSpec,
    seed: int,
    label: str,
    targets: list[int],
    made: Sequence[TrajectoryWithRew],
    made_seeds: list[int | None],
    record: CorruptionRecord,
) -> Demonstrations:
    """Return ``demos`` with ``made`` at ``targets``; targets past the end are appended."""
    extra = len(targets) if not record.replace else 0
    trajectories = [*demos.trajectories, *[None] * extra]
    corrupted = np.concatenate([demos.corrupted, np.zeros(extra, dtype=bool)])
    sources = [*demos.sources, *[""] * extra]
    seeds = [*demos.aligned_episode_seeds(), *[None] * extra]
    for target, trajectory, episode_seed in zip(targets, made, made_seeds, strict=True):
        trajectories[target] = trajectory
        corrupted[target] = True
        sources[target] = label
        seeds[target] = episode_seed
    return Demonstrations(
        tuple(trajectories),
        corrupted,
        spec.name,
        seed,
        tuple(sources),
        copy.deepcopy(dict(demos.info)),
        episode_seeds=tuple(seeds) if any(s is not None for s in seeds) else None,
        corruptions=(*demos.corruptions, record),
        clean_seed=demos.seed if demos.clean_seed is None else demos.clean_seed,
    )


def _check_arguments(
    demos: Demonstrations, spec: EnvSpec, count: int, seed: int, replace: bool
) -> None:
    if demos.env != spec.name:
        raise ValueError(
            f"The demonstrations are of environment '{demos.env}', "
            f"but the corruption was given environment '{spec.name}'."
        )
    if isinstance(count, bool) or not isinstance(count, int | np.integer) or count < 0:
        raise ValueError(f"count must be a non-negative integer, got {count!r}.")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}.")
    n_clean = int(np.count_nonzero(~demos.corrupted))
    if replace and count > n_clean:
        raise ValueError(
            f"Cannot corrupt {count} of the given demonstrations in replace mode: the dataset "
            f"has only {n_clean} clean ones (of {len(demos)})."
        )


def _check_disjoint(demos: Demonstrations, expert: Demonstrations) -> None:
    """Refuse fresh expert demonstrations that replay an episode of the given ones."""
    given = {s for s in demos.aligned_episode_seeds() if s is not None}
    shared = sorted(given.intersection(expert.aligned_episode_seeds()))
    if shared:
        raise ValueError(
            f"The fresh expert demonstrations share episode seeds {shared} with the given "
            f"ones; corrupt with another seed."
        )


def _changed_fraction(
    name: str, original: TrajectoryWithRew, made: TrajectoryWithRew, index: int
) -> float:
    """Return the share of actions a relabeling changed; raise if it changed none."""
    before, after = np.asarray(original.acts), np.asarray(made.acts)
    if before.shape != after.shape:
        raise ValueError(
            f"Corruption '{name}' gave trajectory {index} actions of shape {after.shape}; "
            f"the demonstration it relabels has {before.shape}."
        )
    differs = (before != after).reshape(len(before), -1).any(axis=1)
    if not differs.any():
        raise ValueError(
            f"Corruption '{name}' left trajectory {index} unchanged (every action kept), so it "
            f"cannot be labeled corrupted."
        )
    return float(differs.mean())


def validate_corruption(obj: Any) -> None:
    """Registry check: an entry point of ``harness.corruptions`` is a Corruption subclass."""
    if not (isinstance(obj, type) and issubclass(obj, Corruption)):
        raise TypeError(f"expected a subclass of harness.Corruption, got {obj!r}")
