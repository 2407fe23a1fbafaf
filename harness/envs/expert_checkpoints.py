"""Resumable expert training: a run's agent, replay buffer and progress saved between chunks.

An off-policy recipe too long for one sitting (LunarLanderContinuous's 500k
SAC steps) trains in chunks; after each one the folder ``DIR`` holds

* ``<env>.zip``: the agent, as ``model.save`` wrote it;
* ``<env>.buffer.npz``: the filled part of the replay buffer as plain arrays
  (``numpy.load`` with ``allow_pickle=False``: data, never code);
* ``<env>.progress.json``: steps done and training seconds so far.

Resuming loads all three and continues ``learn`` with
``reset_num_timesteps=False`` against the recipe's full step count, so the
learning-rate schedule and SB3's progress follow the whole run. A resumed run
is reproducible from its chunk boundaries (the agent's generators are reseeded
from the recipe's seed and the step count at each resume), but it is not
bit-identical to an uninterrupted run: the training environment restarts at
a fresh episode.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

if TYPE_CHECKING:
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

#: The replay buffer's arrays that a checkpoint stores (the filled rows only).
_BUFFER_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


@dataclass(frozen=True)
class CheckpointPaths:
    """The three files of one environment's checkpoint.

    Attributes:
        model: The agent's zip.
        buffer: The replay buffer's arrays.
        progress: Steps done and seconds so far (JSON).

    """

    model: Path
    buffer: Path
    progress: Path

    @classmethod
    def of(cls, folder: Path, env: str) -> CheckpointPaths:
        """Return the checkpoint paths of ``env`` in ``folder``."""
        return cls(
            folder / f"{env}.zip", folder / f"{env}.buffer.npz", folder / f"{env}.progress.json"
        )

    def exists(self) -> bool:
        """Whether a complete checkpoint is stored."""
        return self.model.is_file() and self.buffer.is_file() and self.progress.is_file()


def save(model: OffPolicyAlgorithm, paths: CheckpointPaths, seconds: float) -> None:
    """Write the agent, its replay buffer and the progress (each file replaced atomically)."""
    paths.model.parent.mkdir(parents=True, exist_ok=True)
    buffer = model.replay_buffer
    filled = buffer.buffer_size if buffer.full else buffer.pos
    arrays = {name: getattr(buffer, name)[:filled] for name in _BUFFER_ARRAYS}
    progress = {
        "num_timesteps": int(model.num_timesteps),
        "train_seconds": round(seconds, 1),
        "buffer_pos": int(buffer.pos),
        "buffer_full": bool(buffer.full),
    }
    model.save(paths.model.with_suffix(".zip.tmp"))
    # np.savez appends .npz to a name without it; the temporary name keeps it.
    tmp_buffer = paths.buffer.with_name(paths.buffer.name + ".tmp.npz")
    np.savez_compressed(tmp_buffer, **arrays)
    paths.progress.with_suffix(".json.tmp").write_text(json.dumps(progress, indent=2) + "\n")
    paths.model.with_suffix(".zip.tmp").replace(paths.model)
    tmp_buffer.replace(paths.buffer)
    paths.progress.with_suffix(".json.tmp").replace(paths.progress)


def restore(model: OffPolicyAlgorithm, paths: CheckpointPaths) -> dict[str, Any]:
    """Fill ``model``'s (fresh) replay buffer from the checkpoint; return the progress record."""
    progress = json.loads(paths.progress.read_text())
    buffer = model.replay_buffer
    with np.load(paths.buffer, allow_pickle=False) as arrays:
        for name in _BUFFER_ARRAYS:
            stored = arrays[name]
            getattr(buffer, name)[: len(stored)] = stored
    buffer.pos = progress["buffer_pos"]
    buffer.full = progress["buffer_full"]
    return progress


class StopAfter(BaseCallback):
    """Ends ``learn`` after ``steps`` environment steps (one chunk of a resumable run).

    Args:
        steps: Environment steps of the chunk.

    """

    def __init__(self, steps: int) -> None:
        super().__init__()
        self.steps = steps

    def _on_step(self) -> bool:
        return self.n_calls < self.steps
