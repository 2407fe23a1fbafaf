"""A dataset of demonstrations together with its ground truth."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # imitation imports torch; keep `import harness` light.
    from imitation.data.types import TrajectoryWithRew


@dataclass(frozen=True)
class Demonstrations:
    """Demonstrations of one environment, with which of them are corrupted.

    Attributes:
        trajectories: The demonstrations, imitation ``TrajectoryWithRew``
            objects (observations ``(T + 1, *obs_shape)``, actions
            ``(T, *act_shape)``, rewards ``(T,)``).
        corrupted: Ground truth, shape ``(D,)`` bool: ``True`` where a
            corruption changed or made the demonstration. Learners never see it.
        env: Registry name of the environment the data came from.
        seed: Seed the data was generated with, ``None`` for imported data.
        sources: Per demonstration, what made it: ``"expert"`` or a corruption name.
        info: Further provenance (corruption options, the clean dataset's
            seed, the multi-agent team layout), JSON-serializable.

    """

    trajectories: tuple[TrajectoryWithRew, ...]
    corrupted: np.ndarray
    env: str
    seed: int | None = None
    sources: tuple[str, ...] = ()
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "trajectories", tuple(self.trajectories))
        corrupted = np.asarray(self.corrupted, dtype=bool)
        object.__setattr__(self, "corrupted", corrupted)
        sources = tuple(self.sources) or ("expert",) * len(self.trajectories)
        object.__setattr__(self, "sources", sources)
        if corrupted.shape != (len(self.trajectories),):
            raise ValueError(
                f"corrupted has shape {corrupted.shape}, but there are "
                f"{len(self.trajectories)} trajectories."
            )
        if len(sources) != len(self.trajectories):
            raise ValueError(
                f"sources has {len(sources)} entries, but there are "
                f"{len(self.trajectories)} trajectories."
            )

    def __len__(self) -> int:
        return len(self.trajectories)

    @classmethod
    def clean(
        cls, trajectories: Sequence[TrajectoryWithRew], env: str, seed: int | None = None
    ) -> Demonstrations:
        """Wrap expert trajectories: none corrupted."""
        return cls(tuple(trajectories), np.zeros(len(trajectories), dtype=bool), env, seed)

    @property
    def n_transitions(self) -> int:
        """Total number of (state, action) pairs."""
        return int(sum(len(t.acts) for t in self.trajectories))
