"""The interface of a corruption: a way to make some demonstrations wrong, with ground truth."""

from __future__ import annotations

import abc
from typing import Any, ClassVar

from harness.dataset import Demonstrations
from harness.envs.spec import EnvSpec
from harness.learner import NoOptions
from harness.options import build_options


class Corruption(abc.ABC):
    """Makes ``count`` corrupted demonstrations and labels them.

    Registered in the entry-point group ``harness.corruptions`` as a subclass.
    Like a learner, it declares its options as a frozen dataclass ``Options``.
    The first line of the class docstring is what ``harness list`` shows.
    """

    Options: ClassVar[type] = NoOptions

    def __init__(self, options: Any = None) -> None:
        if not isinstance(options, self.Options):
            options = build_options(
                self.Options, options, owner=f"corruption {type(self).__name__}"
            )
        self.options = options

    @classmethod
    def description(cls) -> str:
        """Return the first line of the class docstring."""
        doc = (cls.__doc__ or "").strip()
        return doc.splitlines()[0] if doc else ""

    @abc.abstractmethod
    def apply(
        self, demos: Demonstrations, spec: EnvSpec, count: int, *, seed: int, replace: bool = False
    ) -> Demonstrations:
        """Return a new dataset with ``count`` corrupted demonstrations.

        Args:
            demos: The clean dataset; never mutated.
            spec: The environment the demonstrations come from.
            count: How many corrupted demonstrations the result holds.
            seed: Seed of every random choice.
            replace: Corrupt ``count`` of the given demonstrations instead of
                adding ``count`` new ones.

        Returns:
            The dataset with ``corrupted`` marking exactly the corrupted demonstrations.

        """


def validate_corruption(obj: Any) -> None:
    """Registry check: an entry point of ``harness.corruptions`` is a Corruption subclass."""
    if not (isinstance(obj, type) and issubclass(obj, Corruption)):
        raise TypeError(f"expected a subclass of harness.Corruption, got {obj!r}")
