"""The harness's version, in a module of its own so any layer may record it."""

__version__ = "0.1.0"
