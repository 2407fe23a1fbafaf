"""Importing demonstrations a user already has: imitation datasets and Minari datasets."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from harness.dataset import Demonstrations
from harness.demos.files import DatasetError, read_trajectories, validate

if TYPE_CHECKING:
    from harness.envs.spec import EnvSpec


def from_imitation(path: Path | str, spec: EnvSpec) -> Demonstrations:
    """Import demonstrations that imitation's ``serialize.save`` wrote (any of its formats).

    The trajectories are validated against ``spec`` and taken as clean expert
    data; ``info`` records where they came from.

    Raises:
        DatasetError: The data cannot be read, lacks rewards or does not fit ``spec``.

    """
    path = Path(path)
    if not path.exists():
        raise DatasetError(path, "does not exist.")
    trajectories = read_trajectories(path)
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
