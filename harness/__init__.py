"""A benchmark harness for imitation learning from partly wrong demonstrations.

Importing this package imports no plugin: learners, corruptions and
environments are found through entry points and loaded on first use
(:mod:`harness.plugins`).
"""

from harness.corruption import Corrupted, Corruption
from harness.dataset import Demonstrations
from harness.envs.spec import EnvSpec, ReferenceReturns
from harness.learner import FitResult, Learner
from harness.policy import Policy
from harness.task import Task
from harness.version import __version__

__all__ = [
    "Corrupted",
    "Corruption",
    "Demonstrations",
    "EnvSpec",
    "FitResult",
    "Learner",
    "Policy",
    "ReferenceReturns",
    "Task",
    "__version__",
]
