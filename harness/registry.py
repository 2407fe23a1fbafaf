"""Named registries of learners, corruptions and environments, filled from entry points.

Every learner, corruption and environment, the built-in ones included, is an
entry point of an installed distribution in one of three groups
(``harness.learners``, ``harness.corruptions``, ``harness.envs``). A registry
works in two phases, like flake8's plugin finder:

1. *Discovery* lists the group's entry points (name, distribution, version,
   ``module:attr``) without importing any of them. Two distributions that
   register the same name make discovery fail with an error naming both.
2. *Loading* imports one entry point on first use and caches it. A plugin that
   fails to import raises :class:`PluginLoadError`, naming its distribution;
   every other plugin keeps working.

An unknown name raises :class:`UnknownNameError`, which lists the known names and
suggests the closest one.
"""

from __future__ import annotations

import difflib
import importlib.metadata as metadata
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

T = TypeVar("T")

LEARNERS_GROUP = "harness.learners"
CORRUPTIONS_GROUP = "harness.corruptions"
ENVS_GROUP = "harness.envs"


class RegistryError(Exception):
    """Base class of the errors raised by a registry."""


class UnknownNameError(RegistryError, KeyError):
    """A name that no installed distribution registers."""

    def __str__(self) -> str:
        # KeyError's own __str__ would wrap the message in quotes.
        return str(self.args[0])


class DuplicateNameError(RegistryError):
    """Two entry points of one group share a name."""


class PluginLoadError(RegistryError):
    """An entry point could not be imported or has the wrong type."""


@dataclass(frozen=True)
class PluginInfo:
    """One discovered entry point, known without importing it.

    Attributes:
        name: The registry key (the entry point's name).
        group: The entry-point group, e.g. ``"harness.learners"``.
        value: The ``"module:attr"`` reference the entry point resolves to.
        distribution: Name of the installed distribution that provides it.
        version: That distribution's version.

    """

    name: str
    group: str
    value: str
    distribution: str
    version: str


def _distribution_of(entry_point: metadata.EntryPoint) -> tuple[str, str]:
    dist = getattr(entry_point, "dist", None)
    if dist is None:
        return "<unknown distribution>", ""
    return dist.metadata["Name"], dist.version


class Registry(Generic[T]):
    """Plugins of one entry-point group, keyed by entry-point name.

    Args:
        kind: Human name of what is registered ("learner", "corruption", ...),
            used in error messages.
        group: The entry-point group to read.
        validate: Called on every loaded object; raises ``TypeError`` with a
            message when the object is not of the expected kind.
        entry_points: Entry points to use instead of the installed ones (tests
            build :class:`importlib.metadata.EntryPoint` objects directly).

    """

    def __init__(
        self,
        kind: str,
        group: str,
        validate: Callable[[Any], None] | None = None,
        entry_points: Iterable[metadata.EntryPoint] | None = None,
    ) -> None:
        self.kind = kind
        self.group = group
        self._validate = validate
        self._given = None if entry_points is None else tuple(entry_points)
        self._entries: dict[str, tuple[PluginInfo, metadata.EntryPoint]] | None = None
        self._loaded: dict[str, T] = {}

    def _discover(self) -> dict[str, tuple[PluginInfo, metadata.EntryPoint]]:
        if self._entries is not None:
            return self._entries
        found = self._given
        if found is None:
            found = tuple(metadata.entry_points(group=self.group))
        entries: dict[str, tuple[PluginInfo, metadata.EntryPoint]] = {}
        for ep in sorted(found, key=lambda e: (e.name, e.value)):
            dist, version = _distribution_of(ep)
            info = PluginInfo(ep.name, self.group, ep.value, dist, version)
            if ep.name in entries:
                other = entries[ep.name][0]
                if (other.distribution, other.value) == (dist, ep.value):
                    # The same distribution seen twice on sys.path (e.g. an
                    # editable install beside a build directory) is one plugin.
                    continue
                raise DuplicateNameError(
                    f"The {self.kind} name '{ep.name}' is registered twice in entry-point group "
                    f"'{self.group}': by distribution '{other.distribution}' ({other.value}) "
                    f"and by distribution '{dist}' ({ep.value}). Uninstall one of them or "
                    f"rename its entry point."
                )
            entries[ep.name] = (info, ep)
        self._entries = entries
        return entries

    def names(self) -> list[str]:
        """Return the registered names, sorted, without importing any plugin."""
        return sorted(self._discover())

    def infos(self) -> list[PluginInfo]:
        """Return what is known of every entry point, without importing any plugin."""
        return [info for info, _ in self._discover().values()]

    def info(self, name: str) -> PluginInfo:
        """Return the entry-point facts of ``name``, without importing it."""
        return self._lookup(name)[0]

    def __contains__(self, name: object) -> bool:
        return name in self._discover()

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def _lookup(self, name: str) -> tuple[PluginInfo, metadata.EntryPoint]:
        entries = self._discover()
        if name in entries:
            return entries[name]
        known = sorted(entries)
        message = f"No {self.kind} named '{name}'."
        close = difflib.get_close_matches(name, known, n=1)
        if close:
            message += f" Did you mean '{close[0]}'?"
        message += f" Known {self.kind}s: {', '.join(known) if known else '(none)'}."
        message += (
            f" Run `harness list` to see every {self.kind} and the distribution providing it; "
            f"a package adds one through the entry-point group '{self.group}'."
        )
        raise UnknownNameError(message)

    def load(self, name: str) -> T:
        """Import the plugin registered as ``name`` (once) and return it.

        Raises:
            UnknownNameError: No distribution registers ``name``.
            PluginLoadError: Importing it failed or it is not a valid plugin; the
                message names the distribution and the entry point, and the
                original exception is chained.

        """
        if name in self._loaded:
            return self._loaded[name]
        info, ep = self._lookup(name)
        try:
            obj = ep.load()
            if self._validate is not None:
                self._validate(obj)
        except Exception as exc:
            raise PluginLoadError(
                f"The {self.kind} '{name}' from distribution '{info.distribution}' "
                f"(entry point '{info.value}' in group '{self.group}') failed to load: "
                f"{type(exc).__name__}: {exc}"
            ) from exc
        self._loaded[name] = obj
        return obj

    def load_all(self) -> tuple[dict[str, T], dict[str, PluginLoadError]]:
        """Load every plugin; one that fails does not stop the others.

        Returns:
            The loaded plugins by name, and the load errors by name.

        """
        loaded: dict[str, T] = {}
        failed: dict[str, PluginLoadError] = {}
        for name in self.names():
            try:
                loaded[name] = self.load(name)
            except PluginLoadError as exc:
                failed[name] = exc
        return loaded, failed


def format_load_error(error: PluginLoadError) -> str:
    """Return the message of a load error followed by the traceback of its cause."""
    cause = error.__cause__
    if cause is None:
        return str(error)
    return f"{error}\n" + "".join(traceback.format_exception(cause))
