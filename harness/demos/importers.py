"""Importing demonstrations a user already has: imitation datasets and Minari datasets."""

from __future__ import annotations

import dataclasses
import warnings
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from harness.dataset import Demonstrations
from harness.demos.arrow import read_trajectories
from harness.demos.checks import validate
from harness.demos.errors import DatasetError

if TYPE_CHECKING:
    from imitation.data.types import TrajectoryWithRew

    from harness.envs.spec import EnvSpec


def _from_npz(path: Path) -> list[TrajectoryWithRew]:
    """Read imitation's old ``.npz`` format with ``allow_pickle=False`` (its infos are dropped)."""
    from imitation.data.types import TrajectoryWithRew

    try:
        with np.load(path, allow_pickle=False) as data:
            if "rews" not in data.files:
                raise DatasetError(
                    path, "has no rewards; the harness needs TrajectoryWithRew.", field="rews"
                )
            arrays = {k: data[k] for k in ("obs", "acts", "terminal", "rews", "indices")}
    except DatasetError:
        raise
    except Exception as exc:  # zipfile, KeyError, ValueError (object arrays need pickle)...
        raise DatasetError(
            path, f"cannot be read as imitation's .npz format without unpickling ({exc})."
        ) from exc
    indices, n = arrays["indices"], len(arrays["indices"])
    try:
        obs = np.split(arrays["obs"], indices + np.arange(n) + 1)
        acts = np.split(arrays["acts"], indices)
        rews = np.split(arrays["rews"], indices)
        return [
            TrajectoryWithRew(obs=o, acts=a, infos=None, terminal=bool(t), rews=r.astype(float))
            for o, a, t, r in zip(obs, acts, arrays["terminal"], rews, strict=True)
        ]
    except (ValueError, TypeError, IndexError) as exc:
        raise DatasetError(path, f"holds inconsistent arrays ({exc}).") from exc


def _from_pickle(path: Path) -> list[TrajectoryWithRew]:
    """Unpickle an old imitation file with imitation's own loader: it runs the file's code."""
    from imitation.data import serialize
    from imitation.data.types import TrajectoryWithRew

    warnings.warn(
        f"Unpickling {path}: a pickle can run any code on this machine. Only do this for a "
        "file you made or trust.",
        UnsafeImportWarning,
        stacklevel=3,
    )
    try:
        loaded = list(serialize.load(path))
    except Exception as exc:  # whatever the pickle raises
        raise DatasetError(path, f"cannot be unpickled as imitation trajectories ({exc}).") from exc
    for i, t in enumerate(loaded):
        if not isinstance(t, TrajectoryWithRew):
            raise DatasetError(
                path,
                "has no rewards; the harness needs TrajectoryWithRew.",
                trajectory=i,
                field="rews",
            )
    return [dataclasses.replace(t, infos=None) for t in loaded]


class UnsafeImportWarning(UserWarning):
    """An import that may run code from the imported file (``allow_pickle=True``)."""


def from_imitation(
    path: Path | str, spec: EnvSpec, *, allow_pickle: bool = False
) -> Demonstrations:
    """Import demonstrations that imitation's ``serialize.save`` wrote.

    A directory (imitation's current format) and an ``.npz`` file (an old one)
    are read as data only. Any other file is taken for imitation's oldest
    format, a pickle, and refused unless ``allow_pickle``: unpickling runs
    code from the file. The trajectories are validated against ``spec`` and
    taken as clean expert data; ``info`` records where they came from.

    Args:
        path: The directory or file.
        spec: The environment the data must fit.
        allow_pickle: Unpickle a file that is not a directory or ``.npz``
            (with an :class:`UnsafeImportWarning`). Only for files you trust.

    Raises:
        DatasetError: The data cannot be read, is a pickle and ``allow_pickle``
            is false, lacks rewards or does not fit ``spec``.

    """
    path = Path(path)
    if not path.exists():
        raise DatasetError(path, "does not exist.")
    if path.is_dir():
        trajectories = read_trajectories(path)
    elif zipfile.is_zipfile(path):
        trajectories = _from_npz(path)
    elif allow_pickle:
        trajectories = _from_pickle(path)
    else:
        raise DatasetError(
            path,
            "is neither an imitation trajectory directory nor an .npz file. If it is an old "
            "imitation pickle you trust, pass --allow-pickle (unpickling runs code from the "
            "file); better, convert it once into a directory with imitation's serialize.save.",
        )
    validate(trajectories, path, spec)
    info = {"imported_from": "imitation", "path": str(path)}
    n = len(trajectories)
    return Demonstrations(
        tuple(trajectories), np.zeros(n, dtype=bool), spec.name, None, ("expert",) * n, info
    )


def from_minari(dataset: str | Path, spec: EnvSpec) -> Demonstrations:
    """Import a Minari dataset, by local dataset id or by the path of its directory.

    Needs ``minari`` 0.4.x (the last series for Gymnasium 0.29); nothing is
    downloaded. Episode reset seeds that Minari recorded are kept in
    ``episode_seeds``.

    Raises:
        DatasetError: The dataset cannot be found or read, is of another
            environment, or does not fit ``spec``.
        ModuleNotFoundError: Minari is not installed.

    """
    from imitation.data.types import TrajectoryWithRew

    try:
        import minari
    except ModuleNotFoundError as exc:
        raise ModuleNotFoundError(
            "Importing Minari datasets needs minari 0.4.x: pip install 'minari==0.4.3'."
        ) from exc
    location = Path(dataset)
    try:
        if location.exists():
            data = location / "data" if (location / "data").is_dir() else location
            source = minari.MinariDataset(data)
        else:
            source = minari.load_dataset(str(dataset), download=False)
    except Exception as exc:  # minari raises FileNotFoundError, KeyError, OSError (h5py)...
        raise DatasetError(location, f"cannot be opened as a Minari dataset ({exc}).") from exc
    gym_id = spec.gym_id.rpartition(":")[2]
    if source.env_spec is not None and source.env_spec.id != gym_id:
        raise DatasetError(
            location, f"was recorded in {source.env_spec.id}, not {gym_id}.", field="env_spec"
        )
    trajectories, seeds = [], []
    for i, episode in enumerate(source.iterate_episodes()):
        try:
            trajectories.append(
                TrajectoryWithRew(
                    obs=np.asarray(episode.observations),
                    acts=np.asarray(episode.actions),
                    infos=None,
                    terminal=bool(np.asarray(episode.terminations)[-1])
                    if episode.total_timesteps
                    else False,
                    rews=np.asarray(episode.rewards, dtype=np.float64),
                )
            )
        except ValueError as exc:
            raise DatasetError(location, str(exc), trajectory=i) from exc
        seeds.append(episode.seed)
    validate(trajectories, location, spec)
    info: dict[str, Any] = {"imported_from": "minari", "dataset_id": source.spec.dataset_id}
    n = len(trajectories)
    return Demonstrations(
        tuple(trajectories),
        np.zeros(n, dtype=bool),
        spec.name,
        None,
        ("expert",) * n,
        info,
        episode_seeds=tuple(int(s) for s in seeds) if all(s is not None for s in seeds) else None,
    )
