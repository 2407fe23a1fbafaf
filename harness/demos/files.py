"""Demonstration dataset directories: atomic writing, and loading that validates.

A dataset directory holds::

    DIR/trajectories/   imitation's ``serialize.save`` format (HuggingFace datasets)
    DIR/meta.json       env, seed, corrupted labels, sources, info, harness version,
                        array dtypes and the SHA-256 of every trajectory file

:func:`save` writes a temporary sibling directory and renames it into place, so
``DIR`` is either complete or absent, and refuses to replace an existing
directory unless asked. :func:`load` validates everything and raises
:class:`DatasetError`, naming the file, the trajectory and the field. The same
demonstrations give byte-identical files.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import uuid
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from harness.dataset import CorruptionRecord, Demonstrations
from harness.version import __version__

if TYPE_CHECKING:
    from imitation.data.types import TrajectoryWithRew

    from harness.envs.spec import EnvSpec

#: ``format`` field of ``meta.json``; bump the version on incompatible changes.
FORMAT = "robust-il-harness/demonstrations"
FORMAT_VERSION = 2
META_FILE = "meta.json"
TRAJECTORIES_DIR = "trajectories"


class DatasetError(ValueError):
    """A demonstration dataset on disk is missing, malformed or does not fit its task.

    Attributes:
        path: The offending file or directory.
        trajectory: Index of the offending trajectory, if one is to blame.
        field: The offending field (``"obs"``, ``"acts"``, ``"corrupted"``...), if any.

    """

    def __init__(
        self,
        path: Path | str,
        problem: str,
        *,
        trajectory: int | None = None,
        field: str | None = None,
    ) -> None:
        self.path = Path(path)
        self.trajectory = trajectory
        self.field = field
        where = [str(self.path)]
        if trajectory is not None:
            where.append(f"trajectory {trajectory}")
        if field is not None:
            where.append(f"field '{field}'")
        super().__init__(f"{': '.join(where)}: {problem}")


@contextlib.contextmanager
def _quiet_datasets() -> Iterator[None]:
    """Silence the progress bars of HuggingFace datasets (imitation's storage)."""
    import datasets

    was_enabled = datasets.is_progress_bar_enabled()
    datasets.disable_progress_bars()
    try:
        yield
    finally:
        if was_enabled:
            datasets.enable_progress_bars()


def _digests(root: Path) -> dict[str, str]:
    """SHA-256 of every file under ``root/trajectories``, keyed by relative POSIX path."""
    base = root / TRAJECTORIES_DIR
    files = sorted(p for p in base.rglob("*") if p.is_file())
    return {
        p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest() for p in files
    }


def _json_default(value: Any) -> Any:
    # Corruptions record NumPy scalars and arrays in `info`; store them as JSON numbers/lists.
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON-serializable")


def save(demos: Demonstrations, path: Path | str, *, overwrite: bool = False) -> Path:
    """Write ``demos`` to the dataset directory ``path``, atomically.

    The trajectories are checked first (:func:`validate` without a task), so
    malformed data never reaches the disk.

    Args:
        demos: The demonstrations.
        path: The directory to create.
        overwrite: Replace an existing dataset at ``path`` (still atomically).

    Returns:
        ``path``.

    Raises:
        FileExistsError: ``path`` exists and ``overwrite`` is false.
        DatasetError: The demonstrations are malformed.

    """
    from imitation.data import serialize

    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} already exists; refusing to overwrite it.")
    validate(demos.trajectories, path / TRAJECTORIES_DIR)
    try:
        info = json.loads(json.dumps(dict(demos.info), default=_json_default))
    except TypeError as exc:
        raise DatasetError(
            path / META_FILE, f"is not JSON-serializable: {exc}", field="info"
        ) from exc
    path.parent.mkdir(parents=True, exist_ok=True)
    # A sibling on the same file system, so the final rename is atomic.
    tmp = path.parent / f".{path.name}.partial-{uuid.uuid4().hex[:12]}"
    try:
        tmp.mkdir()
        with _quiet_datasets(), warnings.catch_warnings():
            # imitation encodes every step's info with jsonpickle, which warns each time.
            warnings.filterwarnings("ignore", "keys will default", DeprecationWarning)
            serialize.save(tmp / TRAJECTORIES_DIR, demos.trajectories)
        first = demos.trajectories[0]
        meta = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "harness_version": __version__,
            "env": demos.env,
            "seed": demos.seed,
            "n_trajectories": len(demos),
            "n_transitions": demos.n_transitions,
            "corrupted": [bool(c) for c in demos.corrupted],
            "sources": list(demos.sources),
            "info": info,
            "episode_seeds": None if demos.episode_seeds is None else list(demos.episode_seeds),
            "corruptions": [record.to_json() for record in demos.corruptions],
            "clean_seed": demos.clean_seed,
            "dtypes": {"obs": first.obs.dtype.str, "acts": first.acts.dtype.str},
            "files": _digests(tmp),
        }
        (tmp / META_FILE).write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
        if path.exists():
            old = path.parent / f".{path.name}.replaced-{uuid.uuid4().hex[:12]}"
            os.rename(path, old)
            os.rename(tmp, path)
            shutil.rmtree(old)
        else:
            os.rename(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return path


_REQUIRED_META = (
    "format",
    "format_version",
    "env",
    "seed",
    "n_trajectories",
    "corrupted",
    "sources",
    "info",
    "episode_seeds",
    "corruptions",
    "clean_seed",
    "dtypes",
    "files",
)


def _read_meta(path: Path) -> dict[str, Any]:
    meta_path = path / META_FILE
    if not path.is_dir():
        raise DatasetError(path, "no such dataset directory.")
    if not meta_path.is_file():
        raise DatasetError(
            meta_path,
            "missing: not a harness dataset directory (import an imitation dataset "
            "with `harness demos ENV --from-imitation DIR --out NEW`).",
        )
    try:
        meta = json.loads(meta_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DatasetError(meta_path, f"is not valid JSON ({exc}).") from exc
    for key in _REQUIRED_META:
        if key not in meta:
            raise DatasetError(meta_path, "missing.", field=key)
    if meta["format"] != FORMAT or meta["format_version"] != FORMAT_VERSION:
        raise DatasetError(
            meta_path,
            f"format {meta['format']!r} version {meta['format_version']!r}; this harness "
            f"reads {FORMAT!r} version {FORMAT_VERSION}.",
            field="format",
        )
    return meta


def _check_files(path: Path, meta: dict[str, Any]) -> None:
    for relative, digest in sorted(meta["files"].items()):
        file = path / relative
        if not file.is_file():
            raise DatasetError(file, "missing (listed in meta.json).")
        if hashlib.sha256(file.read_bytes()).hexdigest() != digest:
            raise DatasetError(
                file,
                "SHA-256 differs from meta.json: the file is truncated or was changed after "
                "it was written.",
            )


#: Start of imitation's ``Trajectory`` validation messages, and the field each blames.
_IMITATION_ERRORS = {
    "Degenerate trajectory": "acts",
    "expected one more observations than actions": "obs",
    "infos when present": "infos",
    "rewards must be 1D": "rews",
    "rewards dtype": "rews",
}


def _blamed_field(exc: Exception) -> str | None:
    message = str(exc)
    return next((f for start, f in _IMITATION_ERRORS.items() if message.startswith(start)), None)


def read_trajectories(where: Path, dtypes: dict[str, str] | None = None) -> list[TrajectoryWithRew]:
    """Read an imitation trajectory file or directory into plain ``TrajectoryWithRew`` objects."""
    import datasets
    import jsonpickle
    from imitation.data import serialize
    from imitation.data.types import TrajectoryWithRew

    try:
        with _quiet_datasets():
            raw = serialize.load(where)
            # The infos column, still encoded: most datasets hold only "{}".
            encoded = datasets.load_from_disk(str(where))["infos"] if where.is_dir() else None
    except Exception as exc:  # datasets/pyarrow/numpy raise many types for unreadable data
        raise DatasetError(where, f"cannot be read as imitation trajectories ({exc}).") from exc
    trajectories = []
    for i in range(len(raw)):
        try:
            t = raw[i]
        except Exception as exc:
            raise DatasetError(
                where, f"cannot be read ({exc}).", trajectory=i, field=_blamed_field(exc)
            ) from exc
        if not isinstance(t, TrajectoryWithRew):
            raise DatasetError(
                where,
                "has no rewards; the harness needs TrajectoryWithRew.",
                trajectory=i,
                field="rews",
            )
        if encoded is not None:
            # Saving turns `infos=None` into one "{}" per step; turn it back.
            steps = encoded[i]
            infos = (
                None
                if all(s == "{}" for s in steps)
                else np.array([jsonpickle.decode(s) for s in steps])
            )
        else:
            infos = t.infos
        obs, acts = np.asarray(t.obs), np.asarray(t.acts)
        if dtypes is not None:
            # Arrow lists come back as float64/int64; restore the dtypes that were saved.
            obs, acts = obs.astype(dtypes["obs"]), acts.astype(dtypes["acts"])
        try:
            trajectories.append(
                TrajectoryWithRew(
                    obs=obs,
                    acts=acts,
                    infos=infos,
                    terminal=bool(t.terminal),
                    rews=np.asarray(t.rews, dtype=np.float64),
                )
            )
        except ValueError as exc:
            raise DatasetError(where, str(exc), trajectory=i, field=_blamed_field(exc)) from exc
    return trajectories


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


def read_env_name(path: Path | str) -> str:
    """Return the environment a dataset directory says it holds (``meta.json``'s ``env``).

    Raises:
        DatasetError: ``path`` is not a readable dataset directory.

    """
    return str(_read_meta(Path(path))["env"])


def load(path: Path | str, spec: EnvSpec | None = None) -> Demonstrations:
    """Read and validate the dataset directory ``path``.

    Args:
        path: A directory written by :func:`save`.
        spec: The environment the data must fit (``harness.plugins.get_env(
            read_env_name(path))`` for the registered one); without it only the
            checks that need no environment run.

    Raises:
        DatasetError: Anything is missing, truncated, malformed or does not
            fit the environment; the message names the file, the trajectory
            and the field.

    """
    path = Path(path)
    meta = _read_meta(path)
    meta_path = path / META_FILE
    _check_files(path, meta)
    if spec is not None and spec.name != meta["env"]:
        raise DatasetError(
            meta_path, f"holds demonstrations of '{meta['env']}', not '{spec.name}'.", field="env"
        )
    where = path / TRAJECTORIES_DIR
    trajectories = read_trajectories(where, meta["dtypes"])
    for key in ("corrupted", "sources"):
        if len(meta[key]) != len(trajectories):
            raise DatasetError(
                meta_path,
                f"has {len(meta[key])} entries, but {where} holds "
                f"{len(trajectories)} trajectories.",
                field=key,
            )
    if meta["n_trajectories"] != len(trajectories):
        raise DatasetError(
            meta_path,
            f"says {meta['n_trajectories']}, but {where} holds {len(trajectories)} trajectories.",
            field="n_trajectories",
        )
    validate(trajectories, where, spec)
    try:
        corruptions = tuple(CorruptionRecord.from_json(r) for r in meta["corruptions"])
    except (TypeError, ValueError) as exc:
        raise DatasetError(meta_path, str(exc), field="corruptions") from exc
    seeds = meta["episode_seeds"]
    if seeds is not None and len(seeds) != len(trajectories):
        raise DatasetError(
            meta_path,
            f"has {len(seeds)} entries, but {where} holds {len(trajectories)} trajectories.",
            field="episode_seeds",
        )
    return Demonstrations(
        tuple(trajectories),
        np.asarray(meta["corrupted"], dtype=bool),
        meta["env"],
        meta["seed"],
        tuple(meta["sources"]),
        meta["info"],
        episode_seeds=None if seeds is None else tuple(seeds),
        corruptions=corruptions,
        clean_seed=meta["clean_seed"],
    )
