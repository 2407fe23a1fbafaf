"""Demonstrations as the flat arrays the solver works on.

RM-ENT only needs each transition's state features, its action and the
demonstration it belongs to. Stacking all trajectories once into
``(N, K)`` features, ``(N,)`` actions and ``(N,)`` demonstration indices lets
every later step (likelihoods, gradients, per-demonstration scores) run as a
few vectorized NumPy operations instead of loops over samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from imitation.data.types import Trajectory

    from harness.features import FeatureMap


@dataclass(frozen=True)
class StackedDemos:
    """All transitions of ``D`` demonstrations, stacked.

    Attributes:
        features: State features ``phi(s)`` of every transition, ``(N, K)`` float64.
        actions: The action taken: ``(N,)`` int64 in ``[0, n_actions)`` for
            discrete actions (:func:`stack_demos`), ``(N, A)`` float64 for
            ``Box`` actions (:func:`stack_box_demos`).
        demo: Index of the demonstration each transition comes from, ``(N,)`` int64.
        lengths: Transitions per demonstration, ``(D,)`` int64, all positive.
        n_actions: Number of discrete actions, or the dimension ``A`` of ``Box`` actions.

    """

    features: np.ndarray
    actions: np.ndarray
    demo: np.ndarray
    lengths: np.ndarray
    n_actions: int

    def __post_init__(self) -> None:
        n = len(self.actions)
        if self.features.ndim != 2 or len(self.features) != n or len(self.demo) != n:
            raise ValueError(
                f"features {self.features.shape}, actions {self.actions.shape} and demo "
                f"{self.demo.shape} must hold the same number N of transitions."
            )
        if np.any(self.lengths <= 0):
            empty = int(np.flatnonzero(self.lengths <= 0)[0])
            raise ValueError(f"Demonstration {empty} has no transitions.")

    @property
    def n_demos(self) -> int:
        """Number of demonstrations ``D``."""
        return len(self.lengths)

    @property
    def n_features(self) -> int:
        """Number of state features ``K``."""
        return self.features.shape[1]

    def per_demo(self, values: np.ndarray) -> np.ndarray:
        """Sum per-transition ``values`` ``(N,)`` over each demonstration, ``(D,)``."""
        return np.bincount(self.demo, weights=values, minlength=self.n_demos)

    def subset(self, keep: np.ndarray) -> StackedDemos:
        """Return the demonstrations where the boolean ``keep`` ``(D,)`` is true, renumbered."""
        keep = np.asarray(keep, dtype=bool)
        rows = keep[self.demo]
        renumbered = np.cumsum(keep) - 1
        return StackedDemos(
            features=self.features[rows],
            actions=self.actions[rows],
            demo=renumbered[self.demo[rows]],
            lengths=self.lengths[keep],
            n_actions=self.n_actions,
        )


def stack_observations(demos: Sequence[Trajectory]) -> np.ndarray:
    """Return the observations at which an action was taken, all demonstrations stacked.

    A trajectory holds one more observation than actions (the final state);
    that last observation has no action and is left out.
    """
    return np.concatenate([np.asarray(t.obs)[: len(t.acts)] for t in demos], axis=0)


def stack_demos(
    demos: Sequence[Trajectory], feature_map: FeatureMap, n_actions: int
) -> StackedDemos:
    """Validate discrete-action trajectories and stack them with their features.

    Args:
        demos: imitation trajectories (which guarantee ``T >= 1`` actions and
            ``T + 1`` observations) with integer actions ``(T,)`` or ``(T, 1)``.
        feature_map: A fitted state feature map.
        n_actions: Size of the discrete action space.

    Raises:
        ValueError: A trajectory has actions of another shape, non-integer
            actions or actions outside ``[0, n_actions)``; the message names
            the trajectory and the field.

    """
    actions: list[np.ndarray] = []
    for i, traj in enumerate(demos):
        acts = np.asarray(traj.acts)
        if acts.ndim == 2 and acts.shape[1] == 1:
            acts = acts[:, 0]
        if acts.ndim != 1:
            raise ValueError(
                f"Demonstration {i}: field 'acts' has shape {acts.shape}; RM-ENT needs one "
                "discrete action per step, shape (T,)."
            )
        if not np.all(np.equal(np.mod(acts, 1), 0)):
            raise ValueError(f"Demonstration {i}: field 'acts' holds non-integer actions.")
        acts = acts.astype(np.int64)
        if acts.min() < 0 or acts.max() >= n_actions:
            raise ValueError(
                f"Demonstration {i}: field 'acts' holds actions {acts.min()}..{acts.max()}; "
                f"the action space has {n_actions} actions (0..{n_actions - 1})."
            )
        actions.append(acts)
    return _stacked(demos, feature_map, actions, n_actions)


def stack_box_demos(
    demos: Sequence[Trajectory], feature_map: FeatureMap, low: np.ndarray, high: np.ndarray
) -> StackedDemos:
    """Validate continuous-action trajectories and stack them with their features.

    Args:
        demos: imitation trajectories with actions ``(T, A)`` (or ``(T,)`` for ``A = 1``).
        feature_map: A fitted state feature map.
        low: Lower bounds of the action box, shape ``(A,)``.
        high: Upper bounds, shape ``(A,)``.

    Raises:
        ValueError: A trajectory's actions have another dimension, are not
            finite or leave the box; the message names the trajectory and the field.

    """
    low, high = np.asarray(low, np.float64).ravel(), np.asarray(high, np.float64).ravel()
    actions: list[np.ndarray] = []
    for i, traj in enumerate(demos):
        acts = np.asarray(traj.acts, dtype=np.float64)
        if acts.ndim == 1 and len(low) == 1:
            acts = acts[:, None]
        if acts.ndim != 2 or acts.shape[1] != len(low):
            raise ValueError(
                f"Demonstration {i}: field 'acts' has shape {acts.shape}; the action box "
                f"has {len(low)} dimensions, so RM-ENT needs shape (T, {len(low)})."
            )
        outside = ~np.isfinite(acts) | (acts < low) | (acts > high)
        if outside.any():
            step = int(np.flatnonzero(outside.any(axis=1))[0])
            raise ValueError(
                f"Demonstration {i}: field 'acts' at step {step} is {acts[step].tolist()}, "
                f"outside the action box [{low.tolist()}, {high.tolist()}]."
            )
        actions.append(acts)
    return _stacked(demos, feature_map, actions, len(low))


def _stacked(
    demos: Sequence[Trajectory],
    feature_map: FeatureMap,
    actions: list[np.ndarray],
    n_actions: int,
) -> StackedDemos:
    """Stack validated per-demonstration actions with the features of their observations."""
    lengths = np.asarray([len(acts) for acts in actions], dtype=np.int64)
    features = np.ascontiguousarray(feature_map.transform(stack_observations(demos)), np.float64)
    return StackedDemos(
        features=features,
        actions=np.concatenate(actions),
        demo=np.repeat(np.arange(len(lengths)), lengths),
        lengths=lengths,
        n_actions=n_actions,
    )
