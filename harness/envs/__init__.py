"""Benchmark environments: the spec type and the built-in entries."""

from harness.envs.spec import EnvSpec, ReferenceReturns

__all__ = ["EnvSpec", "ReferenceReturns"]
