"""Names that become parts of file paths: suite, environment and corruption names.

A suite's name becomes its store (``results/NAME.sqlite``) and leaderboard
directory (``leaderboards/NAME``); environment and corruption names read from
result rows become board file names. A name from a file someone else wrote
must never reach outside the directory it is written into, so such names
follow one rule: letters, digits, ``.``, ``_`` and ``-``, starting with a
letter or digit, and no ``..``.
"""

from __future__ import annotations

import re

#: The rule, worded for error messages.
NAME_RULE = "letters, digits, '.', '_' and '-', starting with a letter or digit, without '..'"
_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
#: Longest name: far below every file system's limit on one path component.
MAX_LENGTH = 128


def is_safe_name(name: object) -> bool:
    """Whether ``name`` is a string that follows :data:`NAME_RULE`."""
    return (
        isinstance(name, str)
        and len(name) <= MAX_LENGTH
        and _PATTERN.fullmatch(name) is not None
        and ".." not in name
    )


#: What to say after "which is not a valid name".
NAME_HINT = f"names use {NAME_RULE}; at most {MAX_LENGTH} characters"
