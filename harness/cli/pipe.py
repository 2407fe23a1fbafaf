"""A quiet exit when the reader of standard output goes away (``harness list --json | head``)."""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable
from typing import TypeVar

#: Exit code of a command whose output was cut off by its reader.
CLOSED_PIPE_EXIT = 1

ArgsT = TypeVar("ArgsT")


def tolerate_closed_pipe(run: Callable[[ArgsT], int]) -> Callable[[ArgsT], int]:
    """Wrap a command's ``run`` so a closed standard output ends it without a traceback.

    Standard output is then pointed at ``os.devnull``, so the interpreter's final
    flush of what is still buffered does not fail again at exit (the recipe of
    the Python documentation's ``signal`` module page).
    """

    @functools.wraps(run)
    def wrapped(args: ArgsT) -> int:
        try:
            code = run(args)
            sys.stdout.flush()
        except BrokenPipeError:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return CLOSED_PIPE_EXIT
        return code

    return wrapped
