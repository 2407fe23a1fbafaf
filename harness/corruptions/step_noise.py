"""``step-noise``: expert states, each action replaced by a wrong one with probability ``p``.

A partial corruption: each step of the demonstration keeps the expert's
action with probability ``1 - p`` and otherwise gets an action drawn
uniformly from the *other* ``n - 1`` actions. Drawing only other actions makes
every noisy step a wrong one, so ``p`` is exactly the per-step error rate and
the recorded ``changed_fraction`` is the share of noisy steps.

The steps are drawn conditioned on at least one noisy step, so that every
demonstration labeled corrupted differs from the expert's: the first noisy
step comes from its exact (truncated geometric) law and the steps after it
are independent Bernoulli(``p``) draws. The expected share of noisy steps is
therefore ``p / (1 - (1 - p)^T)`` for a demonstration of ``T`` steps, which
is ``p`` to within 1% once ``(1 - p)^T < 0.01``.

Box actions: the noisy steps (drawn the same way) get Gaussian noise of
standard deviation ``scale`` times the action range ``high - low`` (per
dimension), clipped to the bounds. A noisy step at a bound pushed outward
stays unchanged by the clip, so ``changed_fraction`` can be slightly below
the share of noisy steps; the noise is redrawn if it changed no step at all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from harness.corruptions.kinds import RelabelCorruption
from harness.options import OptionError


@dataclass(frozen=True)
class StepNoiseOptions:
    """Options of step-noise.

    Attributes:
        p: Probability that a step's action is replaced by a wrong one, in ``(0, 1]``.
        scale: Box actions only: standard deviation of the Gaussian noise of
            a noisy step, relative to the action range ``high - low``; positive.

    """

    p: float = 0.2
    scale: float = 0.1

    def __post_init__(self) -> None:
        if not 0.0 < self.p <= 1.0:
            raise OptionError(f"step-noise option 'p' must be in (0, 1], got {self.p}.")
        if not self.scale > 0.0:
            raise OptionError(f"step-noise option 'scale' must be positive, got {self.scale}.")


def noisy_steps(length: int, p: float, rng: np.random.Generator) -> np.ndarray:
    """Draw which of ``length`` steps are noisy: Bernoulli(``p``) each, given at least one.

    Args:
        length: Number of steps (at least 1).
        p: Per-step probability, in ``(0, 1]``.
        rng: The generator.

    Returns:
        A ``(length,)`` bool mask with at least one ``True``.

    """
    mask = np.zeros(length, dtype=bool)
    if p >= 1.0:
        mask[:] = True
        return mask
    # Inverse CDF of the first noisy step k, P(k) ∝ (1 - p)^k p on 0..length-1.
    log_keep = math.log1p(-p)
    at_least_one = -math.expm1(length * log_keep)
    first = int(math.log1p(-rng.random() * at_least_one) // log_keep)
    first = min(first, length - 1)
    mask[first] = True
    mask[first + 1 :] = rng.random(length - first - 1) < p
    return mask


class StepNoise(RelabelCorruption):
    """Expert states; each action is replaced by another, uniformly drawn, with probability p."""

    Options: ClassVar[type] = StepNoiseOptions
    name: ClassVar[str] = "step-noise"

    def relabel(self, actions: np.ndarray, n_actions: int, rng: np.random.Generator) -> np.ndarray:
        """Return ``actions`` with the noisy steps moved to a uniformly drawn other action."""
        if n_actions < 2:
            raise ValueError("step-noise needs at least two actions to make a step wrong.")
        mask = noisy_steps(len(actions), self.options.p, rng)
        # Adding 1..n-1 modulo n gives each other action with equal probability.
        shift = rng.integers(1, n_actions, size=int(mask.sum()))
        labels = actions.copy()
        labels[mask] = (actions[mask] + shift) % n_actions
        return labels

    def relabel_box(
        self, actions: np.ndarray, low: np.ndarray, high: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Return ``actions`` with Gaussian noise on the noisy steps, clipped to the box."""
        mask = noisy_steps(len(actions), self.options.p, rng)
        spread = self.options.scale * (np.asarray(high, np.float64) - low)
        while True:
            labels = actions.copy()
            noise = rng.standard_normal((int(mask.sum()), *actions.shape[1:])) * spread
            noisy = np.clip(actions[mask] + noise, low, high)
            labels[mask] = noisy.astype(actions.dtype)
            if np.any(labels != actions):
                return labels
