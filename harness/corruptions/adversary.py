"""``structured-adversary``: rollouts of a coherent but wrong policy, the permuted expert.

The adversary plays ``permutation[a]`` wherever the expert would play ``a``,
and it is rolled out in the environment, so (unlike action-flip, which
relabels the expert's states) it visits the states its own actions lead to.
Its demonstrations are as self-consistent as the expert's, which makes them
hard to detect by their entropy alone.

The default permutation is the reversal ``a -> n - 1 - a``, except for
environments listed in :data:`DEFAULT_PERMUTATIONS`. In the grid world the
expert only ever moves up or right, so the reversed expert would only push
against the walls of the start corner; with left and right swapped instead,
the adversary walks up the left wall to the upper-left corner and stays
there: a deliberate path that never reaches the goal, like the paper's
adversarial demonstration.

An "anti-expert" trained with reinforcement learning on the negated reward
is not provided: it would need a training run per environment, and on most
built-in tasks the negated reward is maximized by behaviour the other
corruptions already give (MountainCar's and Acrobot's by never reaching the
goal, as the random policy does; CartPole's by dropping the pole, as the
reversed expert does).

Box actions: the adversary plays the expert's action mirrored within the
bounds, ``low + high - a`` (the same mirror as action-flip), rolled out.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from harness.corruptions.kinds import RolloutCorruption, resolve_permutation
from harness.corruptions.policies import MirroredPolicy, PermutedPolicy
from harness.envs.spec import EnvSpec
from harness.policy import Policy

#: Default adversary permutation of the environments where the reversal is a poor adversary.
DEFAULT_PERMUTATIONS: Mapping[str, tuple[int, ...]] = {
    # Actions up, right, down, left: swapping right and left turns the
    # expert's up-or-right into up-or-left.
    "gridworld": (0, 3, 2, 1),
}


@dataclass(frozen=True)
class StructuredAdversaryOptions:
    """Options of structured-adversary.

    Attributes:
        permutation: ``permutation[a]`` is played where the expert plays ``a``;
            ``None`` is the environment's entry of :data:`DEFAULT_PERMUTATIONS`,
            else the reversal ``a -> n - 1 - a`` (discrete actions only).
        deterministic: Permute the expert's greedy action instead of a sampled one.

    """

    permutation: tuple[int, ...] | None = None
    deterministic: bool = False


class StructuredAdversary(RolloutCorruption):
    """Rollouts of the expert composed with an action permutation: a coherent wrong policy."""

    Options: ClassVar[type] = StructuredAdversaryOptions
    name: ClassVar[str] = "structured-adversary"

    def policy(self, spec: EnvSpec, n_actions: int, *, seed: int) -> Policy:
        """Return the expert of ``spec`` (seeded) with its actions permuted."""
        chosen = self.options.permutation
        if chosen is None:
            chosen = DEFAULT_PERMUTATIONS.get(spec.name)
        permutation = resolve_permutation(chosen, n_actions, f"corruption '{self.name}'")
        return PermutedPolicy(
            spec.load_expert(seed), permutation, greedy=self.options.deterministic
        )

    def box_policy(self, spec: EnvSpec, low: np.ndarray, high: np.ndarray, *, seed: int) -> Policy:
        """Return the expert of ``spec`` (seeded) with its actions mirrored within the box."""
        if self.options.permutation is not None:
            raise ValueError(
                f"The corruption '{self.name}' option 'permutation' is for discrete actions; "
                "with Box actions the adversary mirrors the expert within the bounds."
            )
        return MirroredPolicy(spec.load_expert(seed), low, high, greedy=self.options.deterministic)
