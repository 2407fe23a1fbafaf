"""The ``meta.json`` of a dataset directory: its format, its fields and its checksums.

``meta.json`` names the environment, seeds, corrupted labels, sources and
provenance of the demonstrations, the dtypes of their arrays and the SHA-256
of every file under ``trajectories/``. :func:`read_meta` type-checks every
field it holds (reading format version 1 as version 2) and
:func:`check_files` checks that it vouches for exactly the files there.
Both raise :class:`DatasetError` naming the file and the field.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from harness.demos.arrow import NUMERIC_KINDS, is_plain_file_name, read_json
from harness.demos.errors import DatasetError

#: ``format`` field of ``meta.json``; bump the version on incompatible changes.
FORMAT = "robust-il-harness/demonstrations"
FORMAT_VERSION = 2
META_FILE = "meta.json"
TRAJECTORIES_DIR = "trajectories"


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def file_digests(root: Path) -> dict[str, str]:
    """SHA-256 of every file under ``root/trajectories``, keyed by relative POSIX path."""
    base = root / TRAJECTORIES_DIR
    files = sorted(p for p in base.rglob("*") if p.is_file())
    return {p.relative_to(root).as_posix(): _digest(p) for p in files}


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


def read_meta(path: Path) -> dict[str, Any]:
    """Read and type-check ``path/meta.json``, as format version 2 holds it.

    Raises:
        DatasetError: ``path`` is not a dataset directory, or a field of its
            ``meta.json`` is missing or malformed.

    """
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


def check_files(path: Path, meta: dict[str, Any]) -> None:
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
