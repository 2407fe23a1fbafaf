"""Warnings the commands print before they run: environments whose scores cannot be normalized."""

from __future__ import annotations

import sys
from collections.abc import Iterable

from harness.envs.references import missing_message
from harness.envs.spec import REFERENCES_FILE


def warn_missing(envs: Iterable[str]) -> list[str]:
    """Print a warning to stderr for each environment whose spec has no reference returns.

    An environment that is not registered is skipped: the command reports that itself.

    Returns:
        The environments warned about.

    """
    from harness import plugins
    from harness.registry import RegistryError

    warned = []
    for env in dict.fromkeys(envs):
        try:
            spec = plugins.get_env(env)
        except RegistryError:
            continue
        if spec.reference is None:
            where = f"no entry in {REFERENCES_FILE} of package '{spec.reference_package}'"
            print(missing_message(env, where), file=sys.stderr)
            warned.append(env)
    return warned
