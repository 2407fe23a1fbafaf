"""The two kinds of built-in corruption, and the checks they share.

* :class:`RelabelCorruption` keeps the states of expert demonstrations and
  writes new actions (action-flip, random-label, step-noise).
* :class:`RolloutCorruption` rolls out a wrong policy in the environment, so
  its demonstrations visit the states that policy reaches (random,
  structured-adversary); each one replays from its recorded reset seed.

Both work for any environment with a ``Discrete`` action space. A corruption
that also defines its ``Box`` form (:meth:`RelabelCorruption.relabel_box`,
:meth:`RolloutCorruption.box_policy`; every built-in one does) works for a
bounded ``Box`` too, with the same ground truth; the discrete path is taken
for every other space, unchanged.
"""

from __future__ import annotations

import abc
import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING, ClassVar

import gymnasium as gym
import numpy as np

from harness.corruption import Corrupted, Corruption
from harness.envs.spec import EnvSpec
from harness.policy import Policy
from harness.seeding import derive_seed

if TYPE_CHECKING:
    from imitation.data.types import TrajectoryWithRew


def discrete_actions(spec: EnvSpec, owner: str) -> int:
    """Return the number of actions of ``spec``, which must be ``Discrete`` starting at 0.

    Args:
        spec: The environment.
        owner: Who asks, for the error message (``"corruption 'action-flip'"``).

    Raises:
        ValueError: The action space is not ``Discrete(n)`` with actions ``0..n-1``.

    """
    space = spec.spaces[1]
    if not isinstance(space, gym.spaces.Discrete) or int(space.start) != 0:
        raise ValueError(
            f"The {owner} needs a Discrete action space with actions 0..n-1; "
            f"environment '{spec.name}' has {space}."
        )
    return int(space.n)


def box_bounds(spec: EnvSpec, owner: str) -> tuple[np.ndarray, np.ndarray]:
    """Return the bounds ``(low, high)`` of ``spec``'s ``Box`` action space, which must be finite.

    Args:
        spec: The environment.
        owner: Who asks, for the error message.

    Raises:
        ValueError: A bound is infinite (no uniform action or mirror exists then).

    """
    space = spec.spaces[1]
    if not space.is_bounded("both"):
        raise ValueError(
            f"The {owner} needs a bounded Box action space; environment '{spec.name}' has {space}."
        )
    return np.asarray(space.low), np.asarray(space.high)


def mirror(actions: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Return ``low + high - actions``: each action reflected about the centre of the box."""
    return (low + high - np.asarray(actions, dtype=np.float64)).astype(np.asarray(actions).dtype)


def resolve_permutation(
    permutation: Sequence[int] | None, n_actions: int, owner: str
) -> np.ndarray:
    """Return ``permutation`` as an array, or the reversal ``a -> n - 1 - a`` when it is ``None``.

    Args:
        permutation: ``permutation[a]`` replaces action ``a``, or ``None``.
        n_actions: Size of the action space.
        owner: Who asks, for the error message.

    Raises:
        ValueError: ``permutation`` is not a rearrangement of ``0..n_actions-1``.

    """
    if permutation is None:
        return np.arange(n_actions)[::-1].copy()
    values = list(permutation)
    if sorted(values) != list(range(n_actions)):
        raise ValueError(
            f"The {owner} option 'permutation' must list each action 0..{n_actions - 1} once "
            f"(entry a is the action that replaces a), got {values}."
        )
    return np.asarray(values, dtype=np.int64)


class RelabelCorruption(Corruption):
    """A corruption that keeps each demonstration's states and writes new actions."""

    relabels: ClassVar[bool] = True

    @abc.abstractmethod
    def relabel(self, actions: np.ndarray, n_actions: int, rng: np.random.Generator) -> np.ndarray:
        """Return new actions for one demonstration.

        Args:
            actions: The demonstration's actions, shape ``(T,)``; not to be mutated.
            n_actions: Size of the action space.
            rng: The generator of every random choice.

        Returns:
            Actions of shape ``(T,)`` in ``0..n_actions-1``, at least one of
            them different from ``actions``.

        """

    def relabel_box(
        self, actions: np.ndarray, low: np.ndarray, high: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Return new actions for one demonstration of a bounded ``Box`` action space.

        Args:
            actions: The demonstration's actions, shape ``(T, *action_shape)``; not to be mutated.
            low: Lower bounds of the box, shape ``action_shape``.
            high: Upper bounds, shape ``action_shape``.
            rng: The generator of every random choice.

        Returns:
            Actions of the same shape inside ``[low, high]``, at least one
            step different from ``actions``.

        """
        raise NotImplementedError

    def _corrupt(
        self, spec: EnvSpec, originals: Sequence[TrajectoryWithRew], count: int, *, seed: int
    ) -> Corrupted:
        if _defines_box(self, "relabel_box", spec):
            return self._corrupt_box(spec, originals, seed=seed)
        n_actions = discrete_actions(spec, f"corruption '{self.label}'")
        rng = np.random.default_rng(seed)
        made = []
        for i, original in enumerate(originals):
            actions = np.asarray(original.acts)
            new = np.asarray(self.relabel(actions, n_actions, rng))
            if not np.issubdtype(new.dtype, np.integer) or np.any((new < 0) | (new >= n_actions)):
                raise ValueError(
                    f"Corruption '{self.label}' gave demonstration {i} of the {len(originals)} "
                    f"it relabels actions outside 0..{n_actions - 1} (dtype {new.dtype})."
                )
            made.append(dataclasses.replace(original, acts=new.astype(actions.dtype)))
        return Corrupted(tuple(made))

    def _corrupt_box(
        self, spec: EnvSpec, originals: Sequence[TrajectoryWithRew], *, seed: int
    ) -> Corrupted:
        low, high = box_bounds(spec, f"corruption '{self.label}'")
        rng = np.random.default_rng(seed)
        made = []
        for i, original in enumerate(originals):
            actions = np.asarray(original.acts)
            new = np.asarray(self.relabel_box(actions, low, high, rng))
            if (
                new.shape != actions.shape
                or not np.all(np.isfinite(new))
                or np.any((new < low) | (new > high))
            ):
                raise ValueError(
                    f"Corruption '{self.label}' gave demonstration {i} of the {len(originals)} "
                    f"it relabels actions of shape {new.shape} or outside the action box "
                    f"[{low.tolist()}, {high.tolist()}]."
                )
            made.append(dataclasses.replace(original, acts=new.astype(actions.dtype)))
        return Corrupted(tuple(made))


class RolloutCorruption(Corruption):
    """A corruption that rolls out a wrong policy in the environment."""

    relabels: ClassVar[bool] = False

    @abc.abstractmethod
    def policy(self, spec: EnvSpec, n_actions: int, *, seed: int) -> Policy:
        """Return the wrong policy, seeded (SB3 ``predict`` convention).

        Args:
            spec: The environment.
            n_actions: Size of its action space.
            seed: Seed of the policy's randomness.

        """

    def box_policy(self, spec: EnvSpec, low: np.ndarray, high: np.ndarray, *, seed: int) -> Policy:
        """Return the wrong policy of a bounded ``Box`` action space, seeded.

        Args:
            spec: The environment.
            low: Lower bounds of the action box.
            high: Upper bounds of the action box.
            seed: Seed of the policy's randomness.

        """
        raise NotImplementedError

    def _corrupt(
        self, spec: EnvSpec, originals: Sequence[TrajectoryWithRew], count: int, *, seed: int
    ) -> Corrupted:
        from harness.demos import episode_seeds, rollouts

        if _defines_box(self, "box_policy", spec):
            low, high = box_bounds(spec, f"corruption '{self.label}'")
            policy = self.box_policy(spec, low, high, seed=derive_seed(seed, "policy"))
        else:
            n_actions = discrete_actions(spec, f"corruption '{self.label}'")
            policy = self.policy(spec, n_actions, seed=derive_seed(seed, "policy"))
        episodes_seed = derive_seed(seed, "episodes")
        # The policy decides itself whether it samples (see PermutedPolicy's ``greedy``).
        trajectories = rollouts(spec, policy, count, seed=episodes_seed)
        return Corrupted(tuple(trajectories), tuple(episode_seeds(episodes_seed, count)))


def _defines_box(corruption: Corruption, method: str, spec: EnvSpec) -> bool:
    """Whether ``spec`` has ``Box`` actions and ``corruption`` overrides ``method`` for them.

    A corruption without its ``Box`` form falls through to the discrete path,
    whose error names the action space it needs.
    """
    if not isinstance(spec.spaces[1], gym.spaces.Box):
        return False
    base = RelabelCorruption if method == "relabel_box" else RolloutCorruption
    return getattr(type(corruption), method) is not getattr(base, method)
