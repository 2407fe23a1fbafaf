"""The three registries of the harness, read from the installed entry points."""

from __future__ import annotations

from harness.corruption import Corruption, validate_corruption
from harness.envs.spec import EnvSpec, validate_env_spec
from harness.learner import Learner, validate_learner
from harness.registry import CORRUPTIONS_GROUP, ENVS_GROUP, LEARNERS_GROUP, Registry

learners: Registry[type[Learner]] = Registry("learner", LEARNERS_GROUP, validate_learner)
corruptions: Registry[type[Corruption]] = Registry(
    "corruption", CORRUPTIONS_GROUP, validate_corruption
)
envs: Registry[EnvSpec] = Registry("environment", ENVS_GROUP, validate_env_spec)


def get_env(name: str) -> EnvSpec:
    """Return the environment registered as ``name``."""
    spec = envs.load(name)
    if spec.name != name:
        raise ValueError(
            f"Environment entry point '{name}' (distribution "
            f"'{envs.info(name).distribution}') holds a spec named '{spec.name}'."
        )
    return spec


def make_learner(name: str, options=None) -> Learner:
    """Instantiate the learner registered as ``name`` with ``options``."""
    return learners.load(name)(options)


def make_corruption(name: str, options=None) -> Corruption:
    """Instantiate the corruption registered as ``name`` with ``options``."""
    return corruptions.load(name)(options)
