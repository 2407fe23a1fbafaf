"""Checks that trajectories are well-formed and fit a task, before saving and after loading."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np

from harness.demos.errors import DatasetError

if TYPE_CHECKING:
    from imitation.data.types import TrajectoryWithRew

    from harness.envs.spec import EnvSpec


def _first_bad_step(values: np.ndarray) -> int | None:
    """Index of the first step holding NaN or infinity, or ``None``."""
    if not np.issubdtype(values.dtype, np.floating):
        return None
    bad = ~np.isfinite(values.reshape(len(values), -1)).all(axis=1)
    return int(np.argmax(bad)) if bad.any() else None


def _outside(space: gym.Space, values: np.ndarray) -> int | None:
    """Index of the first element of ``values`` outside ``space``, or ``None``."""
    if isinstance(space, gym.spaces.Discrete):
        ints = values.astype(np.int64)
        bad = (ints != values) | (ints < space.start) | (ints >= space.start + space.n)
    elif isinstance(space, gym.spaces.Box):
        flat = values.reshape(len(values), -1)
        bad = ((flat < space.low.reshape(-1)) | (flat > space.high.reshape(-1))).any(axis=1)
    else:
        bad = np.array([not space.contains(v) for v in values], dtype=bool)
    return int(np.argmax(bad)) if bad.any() else None


def validate(
    trajectories: Sequence[TrajectoryWithRew], where: Path | str, spec: EnvSpec | None = None
) -> None:
    """Check demonstrations, raising :class:`DatasetError` on the first problem.

    Always: at least one trajectory; every trajectory non-empty, with finite
    observations, actions and rewards, and the same per-step shapes and dtypes
    as the first. With ``spec``: no more steps than its horizon, observation
    and action shapes match its spaces, actions lie in the action space, and
    discrete observations in the observation space. (Box observations are
    only checked for shape: some environments, LunarLander's among them,
    leave their declared bounds.)

    Args:
        trajectories: The trajectories.
        where: The file or directory named in errors.
        spec: The environment the demonstrations must fit.

    """
    where = Path(where)
    if len(trajectories) == 0:
        raise DatasetError(where, "holds no trajectories.")
    spaces = spec.spaces if spec is not None else None
    ref = trajectories[0]
    for i, t in enumerate(trajectories):
        if len(t.acts) == 0:
            raise DatasetError(where, "is empty (no actions).", trajectory=i, field="acts")
        for name in ("obs", "acts", "rews"):
            values = np.asarray(getattr(t, name))
            if not (np.issubdtype(values.dtype, np.number) or values.dtype == bool):
                raise DatasetError(
                    where, f"has non-numeric dtype {values.dtype}.", trajectory=i, field=name
                )
            step = _first_bad_step(values)
            if step is not None:
                raise DatasetError(
                    where, f"contains NaN or infinity at step {step}.", trajectory=i, field=name
                )
        for name in ("obs", "acts"):
            values, first = np.asarray(getattr(t, name)), np.asarray(getattr(ref, name))
            if values.shape[1:] != first.shape[1:] or values.dtype != first.dtype:
                raise DatasetError(
                    where,
                    f"per-step shape {values.shape[1:]} and dtype {values.dtype} differ from "
                    f"trajectory 0's {first.shape[1:]} and {first.dtype}.",
                    trajectory=i,
                    field=name,
                )
        if spaces is None:
            continue
        if len(t.acts) > spec.horizon:
            raise DatasetError(
                where,
                f"has {len(t.acts)} steps, more than {spec.name}'s horizon of {spec.horizon}.",
                trajectory=i,
                field="acts",
            )
        for name, space in zip(("obs", "acts"), spaces, strict=True):
            values = np.asarray(getattr(t, name))
            if values.shape[1:] != space.shape:
                raise DatasetError(
                    where,
                    f"per-step shape {values.shape[1:]} does not match {spec.name}'s "
                    f"{'observation' if name == 'obs' else 'action'} space {space} "
                    f"(shape {space.shape}).",
                    trajectory=i,
                    field=name,
                )
            if name == "acts" or not isinstance(space, gym.spaces.Box):
                step = _outside(space, values)
                if step is not None:
                    raise DatasetError(
                        where,
                        f"value {values[step].tolist()} at step {step} is outside {space}.",
                        trajectory=i,
                        field=name,
                    )
