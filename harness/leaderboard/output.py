"""Writing a leaderboard directory, replacing only what an earlier write made.

:func:`write` only writes into a new or empty directory or one holding the
marker :data:`MARKER_FILE` (anything else needs ``force``), never through a
symbolic link or outside the directory, each file atomically, and only ever
deletes files that the marker lists from an earlier write, so a file someone
else put there survives. The marker is data read from disk: a name in it that
is not a plain relative path is ignored.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path

#: The file that marks a directory as a leaderboard and lists the files it wrote.
MARKER_FILE = ".harness-leaderboard"
MARKER_FORMAT = "robust-il-harness/leaderboard"


class OutputError(ValueError):
    """An output directory the leaderboard must not write into (or not without ``force``)."""


def marker(names: list[str]) -> str:
    """The marker file's text, listing ``names`` (relative paths of the files written)."""
    document = {
        "format": MARKER_FORMAT,
        "note": "Written by `harness leaderboard`; rewriting this directory replaces and "
        "deletes only the files listed here.",
        "files": names,
    }
    return json.dumps(document, indent=2) + "\n"


def _is_relative_file(name: object) -> bool:
    """Whether ``name`` is a relative POSIX path of plain components (no ``..``, no root)."""
    if not isinstance(name, str) or not name or name.startswith("/") or "\\" in name:
        return False
    return all(part not in ("", ".", "..") and "\x00" not in part for part in name.split("/"))


def _written_before(out: Path) -> set[str] | None:
    """The files the marker in ``out`` lists, or ``None`` when it is missing or malformed."""
    marker = out / MARKER_FILE
    if marker.is_symlink() or not marker.is_file():
        return None
    try:
        document = json.loads(marker.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(document, dict) or document.get("format") != MARKER_FORMAT:
        return None
    names = document.get("files")
    if not isinstance(names, list):
        return None
    return {name for name in names if _is_relative_file(name)}


def check_out(out: str | Path, *, force: bool = False) -> set[str]:
    """Check that a leaderboard may be written into ``out``; return the files it wrote before.

    ``out`` may be missing, empty, or a leaderboard directory (it holds
    :data:`MARKER_FILE`). Any other directory needs ``force``, and then nothing
    in it is deleted.

    Raises:
        OutputError: ``out`` is not a directory, or is someone else's and ``force`` is false.

    """
    out = Path(out)
    if not out.exists() and not out.is_symlink():
        return set()
    if out.is_symlink() or not out.is_dir():
        raise OutputError(f"--out {out} exists and is not a directory.")
    previous = _written_before(out)
    if previous is not None:
        return previous
    if force or not any(out.iterdir()):
        return set()
    raise OutputError(
        f"--out {out} exists and is not a leaderboard directory (it has no valid "
        f"{MARKER_FILE}), so writing there could replace files that are not the "
        "leaderboard's. Choose a new --out, or pass --force to write the leaderboard's files "
        "into it (nothing else in it is deleted)."
    )


def _inside(out: Path, relative: str) -> Path:
    """``out / relative``, refusing a path that leaves ``out`` or passes a symbolic link."""
    if not _is_relative_file(relative):
        raise OutputError(f"Refusing to write {relative!r}: not a plain relative path.")
    path = out
    for part in relative.split("/"):
        path = path / part
        if path.is_symlink():
            raise OutputError(f"Refusing to write through the symbolic link {path}.")
    return path


def _write_atomically(path: Path, content: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(content)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write(files: Mapping[str, bytes], out: str | Path, *, force: bool = False) -> list[Path]:
    """Write rendered files under ``out``, and delete the ones an earlier write made that are gone.

    Args:
        files: Rendered files by relative path (:func:`harness.leaderboard.report.render`).
        out: The leaderboard directory (see :func:`check_out`).
        force: Write into an existing directory that is not a leaderboard's.

    Returns:
        The paths written, in order.

    Raises:
        OutputError: See :func:`check_out`; or a path leaves ``out``.

    """
    out = Path(out)
    previous = check_out(out, force=force)
    targets = {relative: _inside(out, relative) for relative in files}
    written = []
    # First a marker listing the old and the new files, the final one last: a write
    # interrupted at any point leaves a marker that lists every file it made.
    claimed = sorted((previous | set(files)) - {MARKER_FILE})
    _write_atomically(_inside(out, MARKER_FILE), marker(claimed).encode("utf-8"))
    for relative in sorted(targets, key=lambda name: name == MARKER_FILE):
        _write_atomically(targets[relative], files[relative])
        written.append(targets[relative])
    for relative in sorted(previous - set(files)):
        path = _inside(out, relative)
        if path.is_file():
            path.unlink()
            if path.parent != out:
                with contextlib.suppress(OSError):  # not empty: it holds other files
                    path.parent.rmdir()
    return written
