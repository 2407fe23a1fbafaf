"""A dataset of demonstrations together with its ground truth."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # imitation imports torch; keep `import harness` light.
    from imitation.data.types import TrajectoryWithRew


@dataclass(frozen=True)
class CorruptionRecord:
    """What one corruption did to a dataset (the newest last in :attr:`Demonstrations.corruptions`).

    Attributes:
        name: Registry name of the corruption.
        options: Its options, as JSON-serializable values.
        count: How many demonstrations it was asked to corrupt.
        replace: Whether it corrupted given demonstrations (else it added new ones).
        seed: The seed it was applied with.
        indices: Positions of the trajectories it labeled corrupted, ascending.
        changed_fraction: For a relabeling corruption, the share of actions it
            changed in each of ``indices``; ``None`` for one that rolls out.
        episodes: For a multi-agent dataset, the joint episodes it corrupted;
            ``None`` otherwise.

    """

    name: str
    options: Mapping[str, Any]
    count: int
    replace: bool
    seed: int
    indices: tuple[int, ...]
    changed_fraction: tuple[float, ...] | None = None
    episodes: tuple[int, ...] | None = None

    def to_json(self) -> dict[str, Any]:
        """Return the record as plain JSON values (as ``meta.json`` stores it)."""
        record = {
            "name": self.name,
            "options": dict(self.options),
            "count": self.count,
            "replace": self.replace,
            "seed": self.seed,
            "indices": list(self.indices),
            "changed_fraction": None
            if self.changed_fraction is None
            else list(self.changed_fraction),
        }
        if self.episodes is not None:
            record["episodes"] = list(self.episodes)
        return record

    @classmethod
    def from_json(cls, record: Mapping[str, Any]) -> CorruptionRecord:
        """Rebuild a record from :meth:`to_json`'s form.

        Raises:
            ValueError: A field is missing or of the wrong type (the message names it).

        """
        expected = {
            "name": str,
            "options": Mapping,
            "count": int,
            "replace": bool,
            "seed": int,
            "indices": list,
        }
        for key, kind in expected.items():
            value = record.get(key)
            if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
                raise ValueError(f"corruption record field '{key}' must be a {kind.__name__}.")
        if not all(isinstance(i, int) and not isinstance(i, bool) for i in record["indices"]):
            raise ValueError("corruption record field 'indices' must list integers.")
        changed = record.get("changed_fraction")
        if changed is not None and not (
            isinstance(changed, list) and all(isinstance(c, int | float) for c in changed)
        ):
            raise ValueError("corruption record field 'changed_fraction' must list numbers.")
        episodes = record.get("episodes")
        if episodes is not None and not (
            isinstance(episodes, list)
            and all(isinstance(e, int) and not isinstance(e, bool) for e in episodes)
        ):
            raise ValueError("corruption record field 'episodes' must list integers.")
        return cls(
            name=record["name"],
            options=dict(record["options"]),
            count=record["count"],
            replace=record["replace"],
            seed=record["seed"],
            indices=tuple(record["indices"]),
            changed_fraction=None if changed is None else tuple(float(c) for c in changed),
            episodes=None if episodes is None else tuple(episodes),
        )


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
        episode_seeds: Per demonstration, the reset seed that replays its
            states (``None`` where unknown), shape ``(D,)``; ``None`` when no
            demonstration has one.
        corruptions: What each corruption applied to the data did, oldest first.
        clean_seed: Seed of the clean dataset a corrupted one was made from
            (``None`` for clean or imported data).
        info: Free-form provenance (how the data was sampled, the multi-agent
            team layout), JSON-serializable.

    """

    trajectories: tuple[TrajectoryWithRew, ...]
    corrupted: np.ndarray
    env: str
    seed: int | None = None
    sources: tuple[str, ...] = ()
    info: Mapping[str, Any] = field(default_factory=dict)
    episode_seeds: tuple[int | None, ...] | None = None
    corruptions: tuple[CorruptionRecord, ...] = ()
    clean_seed: int | None = None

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
        if self.episode_seeds is not None:
            seeds = tuple(None if s is None else int(s) for s in self.episode_seeds)
            object.__setattr__(self, "episode_seeds", seeds)
            if len(seeds) != len(self.trajectories):
                raise ValueError(
                    f"episode_seeds has {len(seeds)} entries, but there are "
                    f"{len(self.trajectories)} trajectories."
                )
        object.__setattr__(self, "corruptions", tuple(self.corruptions))

    def aligned_episode_seeds(self) -> list[int | None]:
        """Return :attr:`episode_seeds` as a list, ``None`` for every demonstration if unknown."""
        return list(self.episode_seeds) if self.episode_seeds is not None else [None] * len(self)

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
