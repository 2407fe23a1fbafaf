"""``action-flip``: expert states, every action replaced through a fixed permutation.

The paper's adversarial demonstrations: "in the mountain car, we had two
actions 0, 1. If the expert data was taking action 0 with a specific
observation we replaced it with action 1 and vice versa." With ``n`` actions
the default permutation is the reversal ``a -> n - 1 - a`` (CartPole 0 <-> 1,
the grid world up <-> left and right <-> down).

The flipped demonstrations are as consistent as the expert's: a fixed
permutation of a deterministic policy is itself a policy, so no likelihood
criterion can tell the two groups apart when they are equally many.

Fixed points: for an odd ``n`` the reversal keeps the middle action
(MountainCar's "no push", Acrobot's zero torque), and a custom permutation
may keep others. Such actions stay as the expert played them; the share of
changed actions of each demonstration is recorded in the dataset's
corruption record (``changed_fraction``), and a demonstration whose every
action is a fixed point is refused, since it would be labeled corrupted
while unchanged. Pass a permutation without fixed points (e.g. ``[1, 2, 0]``
for three actions) to change every action.

Box actions: each action is mirrored within the bounds, ``a -> low + high - a``
(Pendulum's torque ``u -> -u``). The mirror is an involution, so it is as
consistent as the expert, as a permutation is; its fixed point is the centre
of the box, and an action exactly there stays unchanged (recorded in
``changed_fraction`` as for a discrete fixed point). ``permutation`` has no
meaning there and must be left ``None``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from harness.corruptions.kinds import RelabelCorruption, mirror, resolve_permutation


@dataclass(frozen=True)
class ActionFlipOptions:
    """Options of action-flip.

    Attributes:
        permutation: ``permutation[a]`` replaces action ``a``; ``None`` is the
            reversal ``a -> n - 1 - a``.

    """

    permutation: tuple[int, ...] | None = None


class ActionFlip(RelabelCorruption):
    """Expert states with every action mapped through a fixed permutation (default a -> n-1-a)."""

    Options: ClassVar[type] = ActionFlipOptions
    name: ClassVar[str] = "action-flip"

    def relabel(self, actions: np.ndarray, n_actions: int, rng: np.random.Generator) -> np.ndarray:
        """Return ``permutation[actions]``."""
        permutation = resolve_permutation(
            self.options.permutation, n_actions, f"corruption '{self.name}'"
        )
        return permutation[actions]

    def relabel_box(
        self, actions: np.ndarray, low: np.ndarray, high: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Return the mirrored actions ``low + high - actions``."""
        if self.options.permutation is not None:
            raise ValueError(
                f"The corruption '{self.name}' option 'permutation' is for discrete actions; "
                "Box actions are mirrored within the bounds."
            )
        return mirror(actions, low, high)
