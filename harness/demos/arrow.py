"""Reading imitation's trajectory directories without executing anything from them.

imitation's ``serialize.save`` writes a HuggingFace ``datasets`` directory:
``state.json`` (which Arrow files hold the rows), ``dataset_info.json`` (the
column types) and Arrow IPC stream files with one row per trajectory and the
columns ``obs``, ``acts``, ``infos``, ``terminal`` and ``rews``. Loading it
through imitation decodes every step's ``infos`` with jsonpickle, which can
build any Python object (a ``py/reduce`` entry calls any function), and
imitation's loader unpickles anything that is a file rather than a directory.
Demonstrations are shared between researchers, so this module reads the
directory itself, as data only:

- ``state.json`` as plain JSON; the Arrow files it lists must be plain file
  names inside the directory (no separators, no ``..``, no symbolic links);
- the Arrow files with pyarrow (no extension types are deserialized);
- ``infos`` as plain JSON, refusing jsonpickle's ``py/`` tags.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from harness.demos.errors import DatasetError

if TYPE_CHECKING:
    from imitation.data.types import TrajectoryWithRew

STATE_FILE = "state.json"
INFO_FILE = "dataset_info.json"
#: Columns every trajectory directory has; ``rews`` is checked separately for its own message.
COLUMNS = ("obs", "acts", "infos", "terminal")
#: NumPy dtype kinds a trajectory array may have: bool, signed, unsigned, float.
NUMERIC_KINDS = "biuf"

#: Start of imitation's ``Trajectory`` validation messages, and the field each blames.
_IMITATION_ERRORS = {
    "Degenerate trajectory": "acts",
    "expected one more observations than actions": "obs",
    "infos when present": "infos",
    "rewards must be 1D": "rews",
    "rewards dtype": "rews",
}


def is_plain_file_name(name: object) -> bool:
    """Whether ``name`` names a file directly inside a directory (no separators, no ``..``)."""
    return (
        isinstance(name, str)
        and name not in ("", ".", "..")
        and not any(c in name for c in ("/", "\\", "\x00"))
    )


def read_json(path: Path) -> Any:
    """Parse a JSON file as plain data, raising :class:`DatasetError` when it is not JSON."""
    if path.is_symlink() or not path.is_file():
        raise DatasetError(path, "missing (or not a regular file).")
    try:
        return json.loads(path.read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise DatasetError(path, f"is not valid JSON ({exc}).") from exc


def data_files(where: Path) -> list[Path]:
    """Return the Arrow files that ``where/state.json`` lists, checked to lie inside ``where``."""
    state_path = where / STATE_FILE
    state = read_json(state_path)
    entries = state.get("_data_files") if isinstance(state, dict) else None
    if (
        not isinstance(entries, list)
        or not entries
        or not all(isinstance(e, dict) and "filename" in e for e in entries)
    ):
        raise DatasetError(
            state_path, "does not list the Arrow files, one 'filename' each.", field="_data_files"
        )
    files = []
    for entry in entries:
        name = entry["filename"]
        if not is_plain_file_name(name):
            raise DatasetError(
                state_path,
                f"names the data file {name!r}, which is not a plain file name in {where}.",
                field="_data_files",
            )
        path = where / name
        if path.is_symlink() or not path.is_file():
            raise DatasetError(path, "missing or not a regular file (listed in state.json).")
        files.append(path)
    return files


def _read_columns(files: list[Path]) -> dict[str, list[Any]]:
    import pyarrow as pa

    columns: dict[str, list[Any]] = {}
    for path in files:
        try:
            with pa.OSFile(str(path), "rb") as source:
                table = pa.ipc.open_stream(source).read_all()
            table.validate(full=True)
            names = table.column_names
            if len(set(names)) != len(names):
                raise ValueError(f"duplicate columns {names}")
            found = {name: table.column(name).to_pylist() for name in names}
        except Exception as exc:  # pyarrow raises ArrowInvalid, ArrowTypeError, OSError...
            raise DatasetError(path, f"cannot be read as an Arrow stream ({exc}).") from exc
        if columns and set(found) != set(columns):
            raise DatasetError(
                path, f"has the columns {sorted(found)}, unlike {sorted(columns)} before it."
            )
        for name, values in found.items():
            columns.setdefault(name, []).extend(values)
    return columns


def _array(value: Any, where: Path, i: int, field: str) -> np.ndarray:
    if not isinstance(value, list):
        raise DatasetError(
            where, f"is {type(value).__name__}, not a list.", trajectory=i, field=field
        )
    try:
        array = np.asarray(value)
    except (ValueError, TypeError, OverflowError) as exc:
        raise DatasetError(
            where, f"is not a rectangular array of numbers ({exc}).", trajectory=i, field=field
        ) from exc
    if array.dtype.kind not in NUMERIC_KINDS:
        raise DatasetError(
            where,
            f"holds {array.dtype} values, not numbers (or is not rectangular).",
            trajectory=i,
            field=field,
        )
    return array


def _has_pickle_tag(value: Any) -> bool:
    if isinstance(value, dict):
        return any(
            (isinstance(k, str) and k.startswith("py/")) or _has_pickle_tag(v)
            for k, v in value.items()
        )
    if isinstance(value, list):
        return any(_has_pickle_tag(v) for v in value)
    return False


def _infos(steps: Any, where: Path, i: int) -> np.ndarray | None:
    """Decode one trajectory's infos as plain JSON; ``None`` when every step's is ``{}``."""
    if not isinstance(steps, list) or not all(isinstance(s, str) for s in steps):
        raise DatasetError(where, "is not a list of JSON strings.", trajectory=i, field="infos")
    if all(s == "{}" for s in steps):
        # Saving turns `infos=None` into one "{}" per step; turn it back.
        return None
    decoded = np.empty(len(steps), dtype=object)
    for step, text in enumerate(steps):
        try:
            value = json.loads(text)
        except (ValueError, RecursionError) as exc:
            raise DatasetError(
                where, f"step {step} is not valid JSON ({exc}).", trajectory=i, field="infos"
            ) from exc
        if _has_pickle_tag(value):
            raise DatasetError(
                where,
                f"step {step} holds a jsonpickle 'py/' tag; the harness reads infos as plain "
                "JSON only, since decoding such tags can run code.",
                trajectory=i,
                field="infos",
            )
        decoded[step] = value
    return decoded


def _cast(values: np.ndarray, dtype: str, where: Path, i: int, field: str) -> np.ndarray:
    # Arrow lists come back as float64/int64; restore the dtype that was saved, exactly.
    with np.errstate(invalid="ignore", over="ignore"):
        cast = values.astype(dtype)
    same = np.array_equal(cast, values, equal_nan=cast.dtype.kind == "f")
    if cast.shape != values.shape or not same:
        raise DatasetError(
            where,
            f"holds values that the dtype {dtype} recorded in meta.json cannot represent.",
            trajectory=i,
            field=field,
        )
    return cast


def _blamed_field(exc: Exception) -> str | None:
    message = str(exc)
    return next((f for start, f in _IMITATION_ERRORS.items() if message.startswith(start)), None)


def read_trajectories(where: Path, dtypes: dict[str, str] | None = None) -> list[TrajectoryWithRew]:
    """Read an imitation trajectory directory into ``TrajectoryWithRew`` objects, as data only.

    Args:
        where: The directory ``serialize.save`` wrote.
        dtypes: The ``obs`` and ``acts`` dtypes to restore (a harness dataset's
            ``meta.json`` records them); the Arrow types otherwise.

    Raises:
        DatasetError: ``where`` is not such a directory, a file is malformed,
            a trajectory lacks rewards, or its arrays are not numeric.

    """
    from imitation.data.types import TrajectoryWithRew

    if where.is_symlink() or not where.is_dir():
        raise DatasetError(
            where,
            "is not a trajectory directory (the harness reads imitation's directory format "
            "only; it never unpickles a file).",
        )
    columns = _read_columns(data_files(where))
    missing = [c for c in COLUMNS if c not in columns]
    if missing:
        raise DatasetError(where, f"lacks the column(s) {', '.join(missing)}.")
    if "rews" not in columns:
        raise DatasetError(
            where,
            "has no rewards; the harness needs TrajectoryWithRew.",
            trajectory=0,
            field="rews",
        )
    trajectories = []
    for i in range(len(columns["obs"])):
        obs = _array(columns["obs"][i], where, i, "obs")
        acts = _array(columns["acts"][i], where, i, "acts")
        rews = _array(columns["rews"][i], where, i, "rews")
        if dtypes is not None:
            obs = _cast(obs, dtypes["obs"], where, i, "obs")
            acts = _cast(acts, dtypes["acts"], where, i, "acts")
        terminal = columns["terminal"][i]
        if not isinstance(terminal, bool):
            raise DatasetError(
                where, f"is {terminal!r}, not true or false.", trajectory=i, field="terminal"
            )
        infos = _infos(columns["infos"][i], where, i)
        try:
            trajectories.append(
                TrajectoryWithRew(
                    obs=obs,
                    acts=acts,
                    infos=infos,
                    terminal=terminal,
                    rews=rews.astype(np.float64),
                )
            )
        except ValueError as exc:
            raise DatasetError(where, str(exc), trajectory=i, field=_blamed_field(exc)) from exc
    return trajectories
