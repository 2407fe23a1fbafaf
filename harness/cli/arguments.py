"""Argument types of the command line that reject nonsense at the flag.

argparse reports a value these refuse as ``harness CMD: error: argument
--flag: ...`` with exit code 2.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

#: Most demonstrations one command makes (``demos --n``, ``corrupt --count``).
#: A dataset of that many is far beyond any benchmark and still fits in memory.
MAX_DEMONSTRATIONS = 10_000


def integer(minimum: int, maximum: int | None = None) -> Callable[[str], int]:
    """Return an argparse type: an integer in ``[minimum, maximum]``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not an integer.") from None
        if value < minimum or (maximum is not None and value > maximum):
            bound = f"at least {minimum}" if maximum is None else f"{minimum} to {maximum:,}"
            raise argparse.ArgumentTypeError(f"must be {bound}, got {value}.")
        return value

    parse.__name__ = "integer"
    return parse


def positive_seconds(text: str) -> float:
    """An argparse type: a finite number of seconds above 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number of seconds.") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number of seconds above 0, got {text}.")
    return value
