"""Demonstration dataset directories: atomic writing, and loading that validates.

A dataset directory holds::

    DIR/trajectories/   imitation's ``serialize.save`` format (HuggingFace datasets)
    DIR/meta.json       env, seed, corrupted labels, sources, info, harness version,
                        array dtypes and the SHA-256 of every trajectory file

:func:`save` writes a temporary sibling directory and renames it into place, so
``DIR`` is either complete or absent; it replaces only an empty directory or a
dataset directory, and only when asked. :func:`load` reads data only (JSON and
Arrow, never pickle or jsonpickle: datasets come from other people), requires
checksums of every trajectory file, validates everything and raises
:class:`DatasetError`, naming the file, the trajectory and the field. The same
demonstrations give byte-identical files.
"""

from __future__ import annotations

import contextlib
import dataclasses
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
from harness.demos.arrow import NUMERIC_KINDS, is_plain_file_name, read_json, read_trajectories
from harness.demos.errors import DatasetError
from harness.version import __version__

if TYPE_CHECKING:
    from imitation.data.types import TrajectoryWithRew

    from harness.envs.spec import EnvSpec

#: ``format`` field of ``meta.json``; bump the version on incompatible changes.
FORMAT = "robust-il-harness/demonstrations"
FORMAT_VERSION = 2
META_FILE = "meta.json"
TRAJECTORIES_DIR = "trajectories"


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


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _digests(root: Path) -> dict[str, str]:
    """SHA-256 of every file under ``root/trajectories``, keyed by relative POSIX path."""
    base = root / TRAJECTORIES_DIR
    files = sorted(p for p in base.rglob("*") if p.is_file())
    return {p.relative_to(root).as_posix(): _digest(p) for p in files}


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
            "files": _digests(tmp),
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


_HEX = frozenset("0123456789abcdef")


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _numeric_dtype(value: Any) -> bool:
    try:
        return isinstance(value, str) and np.dtype(value).kind in NUMERIC_KINDS
    except Exception:  # NumPy's parser raises TypeError, ValueError, SyntaxError...
        return False


#: Every field of ``meta.json`` the reader uses: what it must be, and a test of it.
_META_FIELDS: dict[str, tuple[str, Any]] = {
    "format": ("a string", lambda v: isinstance(v, str)),
    "format_version": ("an integer", _is_int),
    "env": ("a non-empty string", lambda v: isinstance(v, str) and v != ""),
    "seed": ("an integer or null", lambda v: v is None or _is_int(v)),
    "n_trajectories": ("a positive integer", lambda v: _is_int(v) and v > 0),
    "corrupted": (
        "a list of true/false",
        lambda v: isinstance(v, list) and all(isinstance(c, bool) for c in v),
    ),
    "sources": (
        "a list of non-empty strings",
        lambda v: isinstance(v, list) and all(isinstance(c, str) and c for c in v),
    ),
    "info": ("a JSON object", lambda v: isinstance(v, dict)),
    "episode_seeds": (
        "null or a list of integers and nulls",
        lambda v: v is None or (isinstance(v, list) and all(s is None or _is_int(s) for s in v)),
    ),
    "corruptions": (
        "a list of corruption records (JSON objects)",
        lambda v: isinstance(v, list) and all(isinstance(r, dict) for r in v),
    ),
    "clean_seed": ("an integer or null", lambda v: v is None or _is_int(v)),
    "dtypes": (
        "an object with numeric NumPy dtypes 'obs' and 'acts' (like '<f4')",
        lambda v: isinstance(v, dict) and all(_numeric_dtype(v.get(k)) for k in ("obs", "acts")),
    ),
    "files": (
        "an object of SHA-256 hex digests by file path",
        lambda v: (
            isinstance(v, dict)
            and all(isinstance(d, str) and len(d) == 64 and set(d) <= _HEX for d in v.values())
        ),
    ),
}
#: The fields format version 1 kept in ``info``, with their value when absent there.
_MOVED_FROM_INFO: dict[str, Any] = {"episode_seeds": None, "corruptions": [], "clean_seed": None}
#: Fields that may be absent (older or hand-written datasets); checked when present.
_OPTIONAL_META: dict[str, tuple[str, Any]] = {
    "harness_version": ("a string", lambda v: isinstance(v, str)),
    "n_transitions": ("a positive integer", lambda v: _is_int(v) and v > 0),
}


def _describe(value: Any) -> str:
    text = json.dumps(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _read_meta(path: Path) -> dict[str, Any]:
    meta_path = path / META_FILE
    if path.is_symlink() or not path.is_dir():
        raise DatasetError(path, "no such dataset directory.")
    if not meta_path.exists():
        raise DatasetError(
            meta_path,
            "missing: not a harness dataset directory (import an imitation dataset "
            "with `harness demos ENV --from-imitation DIR --out NEW`).",
        )
    meta = read_json(meta_path)
    if not isinstance(meta, dict):
        raise DatasetError(meta_path, f"holds {_describe(meta)}, not a JSON object.")
    if meta.get("format_version") == 1 and isinstance(meta.get("info"), dict):
        # Version 1 kept the typed provenance in `info`; read it as version 2 holds it.
        info = dict(meta["info"])
        meta = {
            **meta,
            "info": info,
            **{key: info.pop(key, default) for key, default in _MOVED_FROM_INFO.items()},
        }
    for key in _META_FIELDS:
        if key not in meta:
            raise DatasetError(meta_path, "missing.", field=key)
    if meta["format"] != FORMAT or meta["format_version"] not in (1, FORMAT_VERSION):
        raise DatasetError(
            meta_path,
            f"format {meta['format']!r} version {meta['format_version']!r}; this harness "
            f"reads {FORMAT!r} versions 1 and {FORMAT_VERSION}.",
            field="format",
        )
    for key, (kind, test) in {**_META_FIELDS, **_OPTIONAL_META}.items():
        if key in meta and not test(meta[key]):
            raise DatasetError(meta_path, f"must be {kind}, got {_describe(meta[key])}.", field=key)
    return meta


def _check_files(path: Path, meta: dict[str, Any]) -> None:
    """Check that ``meta.json`` vouches for exactly the files under ``trajectories/``."""
    meta_path = path / META_FILE
    listed: dict[str, str] = meta["files"]
    if not listed:
        raise DatasetError(
            meta_path,
            "lists no checksums, so nothing shows that the trajectory files are the ones "
            "that were written. Read it anyway only if you trust it (--no-checksums, "
            "or load(..., verify=False)).",
            field="files",
        )
    base = path / TRAJECTORIES_DIR
    if base.is_symlink() or not base.is_dir():
        raise DatasetError(base, "missing or not a directory.")
    present = {}
    for entry in sorted(base.iterdir()):
        if entry.is_symlink() or not entry.is_file():
            raise DatasetError(entry, "is not a regular file; a dataset holds only files.")
        present[f"{TRAJECTORIES_DIR}/{entry.name}"] = entry
    for relative in sorted(listed):
        head, _, name = relative.partition("/")
        if head != TRAJECTORIES_DIR or not is_plain_file_name(name):
            raise DatasetError(
                meta_path,
                f"lists {relative!r}, which is not a file of {TRAJECTORIES_DIR}/.",
                field="files",
            )
        if relative not in present:
            raise DatasetError(path / relative, "missing (listed in meta.json).")
    unlisted = sorted(set(present) - set(listed))
    if unlisted:
        raise DatasetError(
            present[unlisted[0]], "has no checksum in meta.json; it was not written with it."
        )
    for relative, digest in sorted(listed.items()):
        if _digest(present[relative]) != digest:
            raise DatasetError(
                present[relative],
                "SHA-256 differs from meta.json: the file is truncated or was changed after "
                "it was written.",
            )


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
    meta = _read_meta(path)
    meta_path = path / META_FILE
    if verify:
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
