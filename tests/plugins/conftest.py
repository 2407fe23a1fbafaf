"""Temporary plugin distributions, installed the way pip would: a dist-info folder on sys.path."""

from __future__ import annotations

import sys
import textwrap
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

import pytest

from harness import plugins

Install = Callable[..., Path]


def write_distribution(
    root: Path, name: str, entry_points: Mapping[str, Mapping[str, str]]
) -> Path:
    """Write a dist-info of distribution ``name`` with ``{group: {name: value}}`` entry points."""
    info = root / f"{name.replace('-', '_')}-1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
    lines = []
    for group, eps in entry_points.items():
        lines += [f"[{group}]", *(f"{k} = {v}" for k, v in eps.items()), ""]
    (info / "entry_points.txt").write_text("\n".join(lines))
    return info


@pytest.fixture
def install(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Install]:
    """Install a plugin distribution for one test; the harness registries see it.

    ``install(name, entry_points, modules={"mod": source})`` writes the modules
    and the dist-info under a temporary folder put first on sys.path, and makes
    the three registries of :mod:`harness.plugins` discover again.
    """
    monkeypatch.syspath_prepend(str(tmp_path))
    before = set(sys.modules)

    def _install(
        name: str,
        entry_points: Mapping[str, Mapping[str, str]],
        modules: Mapping[str, str] | None = None,
    ) -> Path:
        for module, source in (modules or {}).items():
            path = tmp_path / Path(*module.split("."))
            path.parent.mkdir(parents=True, exist_ok=True)
            for parent in path.relative_to(tmp_path).parents:
                if parent != Path("."):
                    (tmp_path / parent / "__init__.py").touch()
            path.with_suffix(".py").write_text(textwrap.dedent(source))
        info = write_distribution(tmp_path, name, entry_points)
        for registry in (plugins.learners, plugins.corruptions, plugins.envs):
            monkeypatch.setattr(registry, "_entries", None)
            monkeypatch.setattr(registry, "_loaded", {})
        return info

    yield _install
    for module in set(sys.modules) - before:
        if module.split(".")[0] in {p.name.split(".")[0] for p in tmp_path.iterdir()}:
            del sys.modules[module]
