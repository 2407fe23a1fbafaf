"""``random-label``: expert states with uniformly random action labels.

Every action of the demonstration is redrawn uniformly from the whole action
space, so about ``1/n`` of the labels still agree with the expert by chance.
The draw is conditioned on changing at least one action (redrawn otherwise;
this matters only for very short demonstrations), so that every demonstration
labeled corrupted differs from the expert's.

Box actions: every action is drawn uniformly from the action box.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from harness.corruptions.kinds import RelabelCorruption


class RandomLabel(RelabelCorruption):
    """Expert states with uniformly random action labels."""

    name: ClassVar[str] = "random-label"

    def relabel(self, actions: np.ndarray, n_actions: int, rng: np.random.Generator) -> np.ndarray:
        """Return uniformly random actions, not all equal to ``actions``."""
        while True:
            labels = rng.integers(n_actions, size=actions.shape)
            if np.any(labels != actions):
                return labels

    def relabel_box(
        self, actions: np.ndarray, low: np.ndarray, high: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Return actions drawn uniformly from the box, not all equal to ``actions``."""
        while True:
            labels = rng.uniform(low, high, size=actions.shape).astype(actions.dtype)
            if np.any(labels != actions):
                return labels
