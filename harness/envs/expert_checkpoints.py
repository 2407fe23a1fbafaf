"""Resumable expert training: a run's agent, replay buffer, normalization and progress.

A recipe too long for one sitting (an off-policy one, or ARS's 7,000,000
Hopper steps) trains in chunks; after each one the folder ``DIR`` holds

* ``<env>.zip``: the agent, as ``model.save`` wrote it (stable-baselines3's
  ``load`` unpickles parts of it, so a run resumes only from a folder its
  user wrote, never one received from someone else);
* ``<env>.buffer.npz``: off-policy agents only, the filled part of the replay
  buffer as plain arrays (``numpy.load`` with ``allow_pickle=False``: data,
  never code);
* ``<env>.normalization.npz``: recipes that normalize only, the running
  statistics of ``VecNormalize`` (observations and returns), as plain arrays;
* ``<env>.progress.json``: steps done and training seconds so far.

Resuming loads them and continues ``learn`` with ``reset_num_timesteps=False``
(against the recipe's full step count for off-policy agents, so the
learning-rate schedule and SB3's progress follow the whole run). A resumed run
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
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecEnv

#: The replay buffer's arrays that a checkpoint stores (the filled rows only).
_BUFFER_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")

#: ``VecNormalize``'s running statistics, by the attribute that holds them.
_RUNNING_STATS = ("obs_rms", "ret_rms")


@dataclass(frozen=True)
class CheckpointPaths:
    """The files of one environment's checkpoint.

    Attributes:
        model: The agent's zip.
        buffer: The replay buffer's arrays (off-policy agents).
        normalization: ``VecNormalize``'s running statistics (normalizing recipes).
        progress: Steps done and seconds so far (JSON), written last.

    """

    model: Path
    buffer: Path
    normalization: Path
    progress: Path

    @classmethod
    def of(cls, folder: Path, env: str) -> CheckpointPaths:
        """Return the checkpoint paths of ``env`` in ``folder``."""
        return cls(
            folder / f"{env}.zip",
            folder / f"{env}.buffer.npz",
            folder / f"{env}.normalization.npz",
            folder / f"{env}.progress.json",
        )

    def exists(self) -> bool:
        """Whether a checkpoint is stored (its progress record is written last)."""
        return self.model.is_file() and self.progress.is_file()


def _save_npz(path: Path, arrays: dict[str, np.ndarray]) -> Path:
    # np.savez appends .npz to a name without it; the temporary name keeps it.
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, **arrays)
    return tmp


def save(
    model: BaseAlgorithm, paths: CheckpointPaths, seconds: float, venv: VecEnv | None = None
) -> None:
    """Write the agent, its replay buffer and normalization, and the progress.

    Each file is replaced atomically, the progress record last.

    Args:
        model: The agent.
        paths: Where to write.
        seconds: Training seconds of the whole run so far.
        venv: The training environments; their ``VecNormalize`` statistics
            are saved when they have them.

    """
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
    from stable_baselines3.common.vec_env import VecNormalize

    paths.model.parent.mkdir(parents=True, exist_ok=True)
    progress: dict[str, Any] = {
        "num_timesteps": int(model.num_timesteps),
        "train_seconds": round(seconds, 1),
    }
    written = []
    if isinstance(model, OffPolicyAlgorithm):
        buffer = model.replay_buffer
        filled = buffer.buffer_size if buffer.full else buffer.pos
        arrays = {name: getattr(buffer, name)[:filled] for name in _BUFFER_ARRAYS}
        written.append((_save_npz(paths.buffer, arrays), paths.buffer))
        progress |= {"buffer_pos": int(buffer.pos), "buffer_full": bool(buffer.full)}
    if isinstance(venv, VecNormalize):
        stats = {}
        for name in _RUNNING_STATS:
            rms = getattr(venv, name)
            stats |= {f"{name}.mean": rms.mean, f"{name}.var": rms.var}
            stats[f"{name}.count"] = np.asarray(rms.count)
        written.append((_save_npz(paths.normalization, stats), paths.normalization))
    model.save(paths.model.with_suffix(".zip.tmp"))
    paths.progress.with_suffix(".json.tmp").write_text(json.dumps(progress, indent=2) + "\n")
    paths.model.with_suffix(".zip.tmp").replace(paths.model)
    for tmp, target in written:
        tmp.replace(target)
    paths.progress.with_suffix(".json.tmp").replace(paths.progress)


def restore(
    model: BaseAlgorithm, paths: CheckpointPaths, venv: VecEnv | None = None
) -> dict[str, Any]:
    """Fill ``model``'s fresh replay buffer and ``venv``'s statistics; return the progress."""
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
    from stable_baselines3.common.vec_env import VecNormalize

    progress = json.loads(paths.progress.read_text())
    if isinstance(model, OffPolicyAlgorithm):
        buffer = model.replay_buffer
        with np.load(paths.buffer, allow_pickle=False) as arrays:
            for name in _BUFFER_ARRAYS:
                stored = arrays[name]
                getattr(buffer, name)[: len(stored)] = stored
        buffer.pos = progress["buffer_pos"]
        buffer.full = progress["buffer_full"]
    if isinstance(venv, VecNormalize):
        with np.load(paths.normalization, allow_pickle=False) as stats:
            for name in _RUNNING_STATS:
                rms = getattr(venv, name)
                rms.mean = stats[f"{name}.mean"].copy()
                rms.var = stats[f"{name}.var"].copy()
                rms.count = float(stats[f"{name}.count"])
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
