"""A benchmark harness for imitation learning from partly wrong demonstrations.

Importing this package imports no plugin: learners, corruptions and
environments are found through entry points and loaded on first use
(:mod:`harness.plugins`).
"""

from harness.corruption import Corrupted, Corruption
from harness.dataset import Demonstrations
from harness.envs.spec import EnvSpec, ReferenceReturns
from harness.learner import FitResult, Learner, Policy
from harness.task import Task

__version__ = "0.1.0"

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
