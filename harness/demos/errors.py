"""The error of a demonstration dataset on disk that cannot be used."""

from __future__ import annotations

from pathlib import Path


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
