"""The three registries of the harness, read from the installed entry points.

A corruption's ``name`` and an environment spec's ``name`` are written into
datasets and results, so each must equal the name of its entry point; loading
one that declares another name is a :class:`~harness.registry.PluginLoadError`.
"""

from __future__ import annotations

from operator import attrgetter

from harness.corruption import Corruption, validate_corruption
from harness.envs.spec import EnvSpec, validate_env_spec
from harness.learner import Learner, validate_learner
from harness.registry import CORRUPTIONS_GROUP, ENVS_GROUP, LEARNERS_GROUP, Registry

learners: Registry[type[Learner]] = Registry("learner", LEARNERS_GROUP, validate_learner)
corruptions: Registry[type[Corruption]] = Registry(
    "corruption", CORRUPTIONS_GROUP, validate_corruption, declared_name=attrgetter("name")
)
envs: Registry[EnvSpec] = Registry(
    "environment", ENVS_GROUP, validate_env_spec, declared_name=attrgetter("name")
)


def get_env(name: str) -> EnvSpec:
    """Return the environment registered as ``name``."""
    return envs.load(name)


def make_learner(name: str, options=None) -> Learner:
    """Instantiate the learner registered as ``name`` with ``options``."""
    return learners.load(name)(options)


def make_corruption(name: str, options=None) -> Corruption:
    """Instantiate the corruption registered as ``name`` with ``options``."""
    return corruptions.load(name)(options)
