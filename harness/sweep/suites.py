"""The shipped suites (``harness/suites/NAME.toml``), found by name, and suite files by path."""

from __future__ import annotations

import difflib
import tomllib
from importlib import resources
from pathlib import Path

from harness.sweep.spec import SpecError, SweepSpec, spec_from_mapping

#: Directory of the shipped suites inside the ``harness`` package.
SUITES_DIR = "suites"


def list_suites() -> list[str]:
    """Return the names of the suites shipped in ``harness/suites/``."""
    folder = resources.files("harness").joinpath(SUITES_DIR)
    if not folder.is_dir():
        return []
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_suite(name_or_path: str | Path) -> SweepSpec:
    """Read a suite: a shipped one by name (``"quick"``) or a TOML file by path.

    Raises:
        SpecError: No such suite or file, invalid TOML, or an invalid suite.

    """
    text_path = str(name_or_path)
    path = Path(text_path)
    if path.suffix == ".toml" or path.exists() or "/" in text_path:
        if not path.is_file():
            raise SpecError(f"Suite file '{path}' does not exist.")
        source, text = str(path), path.read_text()
    else:
        shipped = resources.files("harness").joinpath(SUITES_DIR, f"{text_path}.toml")
        if not shipped.is_file():
            known = list_suites()
            raise SpecError(
                f"No suite named '{text_path}'.{_suggestion(text_path, known)} "
                f"Shipped suites: {', '.join(known) or '(none)'}; or give a path to a .toml file."
            )
        source, text = f"suite '{text_path}' ({shipped})", shipped.read_text()
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{source}: invalid TOML: {exc}") from exc
    return spec_from_mapping(raw, source=source)


def _suggestion(name: str, known: list[str]) -> str:
    close = difflib.get_close_matches(name, known, n=1)
    return f" Did you mean '{close[0]}'?" if close else ""
