"""Demonstration dataset directories: atomic writing, and loading that validates.

A dataset directory holds::

    DIR/trajectories/   imitation's ``serialize.save`` format (HuggingFace datasets)
    DIR/meta.json       env, seed, corrupted labels, sources, info, harness version,
                        array dtypes and the SHA-256 of every trajectory file

:func:`save` writes a temporary sibling directory and renames it into place, so
``DIR`` is either complete or absent; it replaces only an empty directory or a
dataset directory, and only when asked. :func:`load` reads data only (JSON and
Arrow, never pickle or jsonpickle: datasets come from other people), requires
checksums of every trajectory file (:mod:`harness.demos.meta`), validates
everything (:mod:`harness.demos.checks`) and raises :class:`DatasetError`,
naming the file, the trajectory and the field. The same demonstrations give
byte-identical files.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import shutil
import uuid
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from harness.dataset import CorruptionRecord, Demonstrations
from harness.demos.arrow import read_trajectories
from harness.demos.checks import validate
from harness.demos.errors import DatasetError
from harness.demos.meta import (
    FORMAT,
    FORMAT_VERSION,
    META_FILE,
    TRAJECTORIES_DIR,
    check_files,
    file_digests,
    read_meta,
)
from harness.version import __version__

if TYPE_CHECKING:
    from imitation.data.types import TrajectoryWithRew

    from harness.envs.spec import EnvSpec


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


def _json_default(value: Any) -> Any:
    # Corruptions record NumPy scalars and arrays in `info`; store them as JSON numbers/lists.
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON-serializable")


def _plain(value: Any) -> Any:
    """``value`` as plain JSON data (NumPy values become numbers and lists)."""
    return json.loads(json.dumps(value, default=_json_default))


def _with_plain_infos(trajectories: Sequence[TrajectoryWithRew]) -> list[TrajectoryWithRew]:
    # imitation stores each step's info with jsonpickle, which writes NumPy values as
    # `py/` tags that :func:`load` refuses; plain JSON data is stored as plain JSON.
    plain = []
    for t in trajectories:
        if t.infos is not None:
            infos = np.empty(len(t.infos), dtype=object)  # one entry per step, never 2-D
            infos[:] = [_plain(info) for info in t.infos]
            t = dataclasses.replace(t, infos=infos)
        plain.append(t)
    return plain


class DestinationError(FileExistsError):
    """The path to write a dataset to holds something that is not a dataset to replace."""


def _check_destination(path: Path, overwrite: bool) -> None:
    """Refuse to write over anything but a harness dataset directory or an empty directory."""
    if not path.exists() and not path.is_symlink():
        return
    if path.is_symlink() or not path.is_dir():
        raise DestinationError(
            f"{path} exists and is not a directory; a dataset is only written to a new path, "
            "or with --force over a dataset directory."
        )
    if not overwrite:
        raise FileExistsError(f"{path} already exists; refusing to overwrite it.")
    entries = sorted(p.name for p in path.iterdir())
    if not entries:
        return
    foreign = [name for name in entries if name not in (META_FILE, TRAJECTORIES_DIR)]
    meta = path / META_FILE
    is_dataset = False
    if meta.is_file() and not meta.is_symlink() and (path / TRAJECTORIES_DIR).is_dir():
        with contextlib.suppress(OSError, ValueError):
            document = json.loads(meta.read_text())
            is_dataset = isinstance(document, dict) and document.get("format") == FORMAT
    if foreign or not is_dataset:
        what = f"holds {', '.join(foreign)}" if foreign else "is not a harness dataset"
        raise DestinationError(
            f"{path} {what}; --force replaces only a harness dataset directory (meta.json and "
            "trajectories/, nothing else) or an empty directory. Choose another --out."
        )


def save(demos: Demonstrations, path: Path | str, *, overwrite: bool = False) -> Path:
    """Write ``demos`` to the dataset directory ``path``, atomically.

    The trajectories are checked first (:func:`validate` without a task), so
    malformed data never reaches the disk. ``path`` must not exist, or, with
    ``overwrite``, be an empty directory or a harness dataset directory
    holding nothing but its ``meta.json`` and ``trajectories/``: nothing
    else is ever replaced or deleted.

    Args:
        demos: The demonstrations.
        path: The directory to create.
        overwrite: Replace an existing dataset at ``path`` (still atomically).

    Returns:
        ``path``.

    Raises:
        FileExistsError: ``path`` exists and ``overwrite`` is false.
        DestinationError: ``path`` is a file, or a directory that is neither
            empty nor a harness dataset (whatever ``overwrite`` says).
        DatasetError: The demonstrations are malformed.
        OSError: ``path`` cannot be written (a read-only folder, say).

    """
    from imitation.data import serialize

    path = Path(path)
    _check_destination(path, overwrite)
    validate(demos.trajectories, path / TRAJECTORIES_DIR)
    try:
        info = _plain(dict(demos.info))
    except TypeError as exc:
        raise DatasetError(
            path / META_FILE, f"is not JSON-serializable: {exc}", field="info"
        ) from exc
    path.parent.mkdir(parents=True, exist_ok=True)
    # A sibling on the same file system, so the final rename is atomic.
    tmp = path.parent / f".{path.name}.partial-{uuid.uuid4().hex[:12]}"
    old = path.parent / f".{path.name}.replaced-{uuid.uuid4().hex[:12]}"
    try:
        tmp.mkdir()
        with _quiet_datasets(), warnings.catch_warnings():
            # imitation encodes every step's info with jsonpickle, which warns each time.
            warnings.filterwarnings("ignore", "keys will default", DeprecationWarning)
            serialize.save(tmp / TRAJECTORIES_DIR, _with_plain_infos(demos.trajectories))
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
            "files": file_digests(tmp),
        }
        (tmp / META_FILE).write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
        _check_destination(path, overwrite)  # again: the slow write gave others time
        if path.exists():
            os.rename(path, old)
            try:
                os.rename(tmp, path)
            except BaseException:
                os.rename(old, path)
                raise
            shutil.rmtree(old)
        else:
            os.rename(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return path


def read_env_name(path: Path | str) -> str:
    """Return the environment a dataset directory says it holds (``meta.json``'s ``env``).

    Raises:
        DatasetError: ``path`` is not a readable dataset directory.

    """
    return str(read_meta(Path(path))["env"])


def load(path: Path | str, spec: EnvSpec | None = None, *, verify: bool = True) -> Demonstrations:
    """Read and validate the dataset directory ``path``; nothing in it is ever executed.

    Every field of ``meta.json`` is type-checked, and the files are read as
    data only (see :mod:`harness.demos.arrow`). The checksums are mandatory:
    ``meta.json`` must list the SHA-256 of every file under ``trajectories/``
    (``state.json`` and ``dataset_info.json`` included) and nothing else.

    Args:
        path: A directory written by :func:`save`.
        spec: The environment the data must fit (``harness.plugins.get_env(
            read_env_name(path))`` for the registered one); without it only the
            checks that need no environment run.
        verify: Check the checksums. ``False`` reads a dataset whose
            ``meta.json`` lists none, or whose files were edited on purpose
            (still as data only, and still validated).

    Raises:
        DatasetError: Anything is missing, truncated, malformed or does not
            fit the environment; the message names the file, the trajectory
            and the field.

    """
    path = Path(path)
    meta = read_meta(path)
    meta_path = path / META_FILE
    if verify:
        check_files(path, meta)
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
    n_transitions = sum(len(t.acts) for t in trajectories)
    if meta.get("n_transitions", n_transitions) != n_transitions:
        raise DatasetError(
            meta_path,
            f"says {meta['n_transitions']}, but {where} holds {n_transitions} transitions.",
            field="n_transitions",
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
