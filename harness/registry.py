"""Named registries of learners, corruptions and environments, filled from entry points.

Every learner, corruption and environment, the built-in ones included, is an
entry point of an installed distribution in one of three groups
(``harness.learners``, ``harness.corruptions``, ``harness.envs``). A registry
works in two phases, like flake8's plugin finder:

1. *Discovery* lists the group's entry points (name, distribution, version,
   ``module:attr``) without importing any of them. Two distributions that
   register the same name are both listed (:meth:`Registry.conflicts`); only
   using that name fails, with a :class:`DuplicateNameError` naming both, so
   every other plugin keeps working.
2. *Loading* imports one entry point on first use and caches it. A plugin that
   fails to import, is of the wrong type or declares a name other than its
   entry point's raises :class:`PluginLoadError`, naming its distribution;
   every other plugin keeps working.

An unknown name raises :class:`UnknownNameError`, which lists the known names and
suggests the closest one.
"""

from __future__ import annotations

import difflib
import importlib.metadata as metadata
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
    """A name that two distributions register in one group, used where it is ambiguous."""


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
        declared_name: Returns the name a loaded object declares itself (a
            corruption's ``name``, an environment's ``name``); loading fails
            unless it equals the entry point's name.
        entry_points: Entry points to use instead of the installed ones (tests
            build :class:`importlib.metadata.EntryPoint` objects directly).

    """

    def __init__(
        self,
        kind: str,
        group: str,
        validate: Callable[[Any], None] | None = None,
        declared_name: Callable[[Any], str] | None = None,
        entry_points: Iterable[metadata.EntryPoint] | None = None,
    ) -> None:
        self.kind = kind
        self.group = group
        self._validate = validate
        self._declared_name = declared_name
        self._given = None if entry_points is None else tuple(entry_points)
        self._entries: dict[str, list[tuple[PluginInfo, metadata.EntryPoint]]] | None = None
        self._loaded: dict[str, T] = {}

    def _discover(self) -> dict[str, list[tuple[PluginInfo, metadata.EntryPoint]]]:
        """Return every entry point by name; a conflicting name has several, by distribution."""
        if self._entries is not None:
            return self._entries
        found = self._given
        if found is None:
            found = tuple(metadata.entry_points(group=self.group))
        entries: dict[str, list[tuple[PluginInfo, metadata.EntryPoint]]] = {}
        for ep in found:
            dist, version = _distribution_of(ep)
            info = PluginInfo(ep.name, self.group, ep.value, dist, version)
            same = entries.setdefault(ep.name, [])
            # The same distribution seen twice on sys.path (e.g. an editable
            # install beside a build directory) is one plugin.
            if all((i.distribution, i.value) != (dist, ep.value) for i, _ in same):
                same.append((info, ep))
        for same in entries.values():
            same.sort(key=lambda pair: (pair[0].distribution, pair[0].value))
        self._entries = entries
        return entries

    def names(self) -> list[str]:
        """Return the registered names, sorted, without importing any plugin.

        A name that two distributions register appears once (see :meth:`conflicts`).
        """
        return sorted(self._discover())

    def infos(self) -> list[PluginInfo]:
        """Return every entry point, by name then distribution, without importing any plugin.

        Both entry points of a conflicting name are included.
        """
        entries = self._discover()
        return [info for name in sorted(entries) for info, _ in entries[name]]

    def conflicts(self) -> dict[str, list[PluginInfo]]:
        """Return the names that several distributions register, with their entry points."""
        return {
            name: [info for info, _ in same]
            for name, same in sorted(self._discover().items())
            if len(same) > 1
        }

    def info(self, name: str) -> PluginInfo:
        """Return the entry-point facts of ``name``, without importing it.

        Raises:
            UnknownNameError: No distribution registers ``name``.
            DuplicateNameError: Several distributions do.

        """
        return self._lookup(name)[0]

    def __contains__(self, name: object) -> bool:
        return name in self._discover()

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def _lookup(self, name: str) -> tuple[PluginInfo, metadata.EntryPoint]:
        entries = self._discover()
        if name in entries:
            same = entries[name]
            if len(same) > 1:
                raise DuplicateNameError(self._ambiguity(name, [info for info, _ in same]))
            return same[0]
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

    def _ambiguity(self, name: str, infos: list[PluginInfo]) -> str:
        registered = " and ".join(
            f"by distribution '{info.distribution}' ({info.value})" for info in infos
        )
        return (
            f"The {self.kind} name '{name}' is registered {len(infos)} times in entry-point "
            f"group '{self.group}': {registered}. Uninstall one of them or rename its entry "
            f"point."
        )

    def load(self, name: str) -> T:
        """Import the plugin registered as ``name`` (once) and return it.

        Raises:
            UnknownNameError: No distribution registers ``name``.
            DuplicateNameError: Several distributions register ``name``.
            PluginLoadError: Importing it failed, it is not a valid plugin or it
                declares another name; the message names the distribution and
                the entry point, and the original exception is chained.

        """
        if name in self._loaded:
            return self._loaded[name]
        info, ep = self._lookup(name)
        try:
            obj = ep.load()
            if self._validate is not None:
                self._validate(obj)
            if self._declared_name is not None:
                declared = self._declared_name(obj)
                if declared != name:
                    raise ValueError(
                        f"it declares the name '{declared}'; a {self.kind} must be registered "
                        f"under its own name (rename the entry point or the {self.kind})"
                    )
        except Exception as exc:
            raise PluginLoadError(
                f"The {self.kind} '{name}' from distribution '{info.distribution}' "
                f"(entry point '{info.value}' in group '{self.group}') failed to load: "
                f"{type(exc).__name__}: {exc}"
            ) from exc
        self._loaded[name] = obj
        return obj

    def load_all(self) -> tuple[dict[str, T], dict[str, RegistryError]]:
        """Load every plugin; one that fails or whose name is ambiguous does not stop the others.

        Returns:
            The loaded plugins by name, and the errors (:class:`PluginLoadError`
            or :class:`DuplicateNameError`) by name.

        """
        loaded: dict[str, T] = {}
        failed: dict[str, RegistryError] = {}
        for name in self.names():
            try:
                loaded[name] = self.load(name)
            except (PluginLoadError, DuplicateNameError) as exc:
                failed[name] = exc
        return loaded, failed
