"""Demonstration datasets: sampling, files on disk, and importing existing data.

- :mod:`harness.demos.sampling`: :func:`rollouts` of any policy, :func:`generate`
  expert demonstrations, :func:`replay` a trajectory from its reset seed.
- :mod:`harness.demos.files`: atomic :func:`save`, and :func:`load` that
  validates and raises :class:`DatasetError` naming the file, trajectory and field.
- :mod:`harness.demos.meta`: the fields and checksums of ``meta.json``.
- :mod:`harness.demos.checks`: :func:`validate` trajectories, alone or against a task.
- :mod:`harness.demos.arrow`: reading imitation's trajectory directories as
  data only (no pickle, no jsonpickle).
- :mod:`harness.demos.importers`: :func:`from_imitation` and :func:`from_minari`.

Trajectories are imitation ``TrajectoryWithRew`` objects: observations
``(T + 1, *obs_shape)``, actions ``(T, *act_shape)``, float64 rewards ``(T,)``,
no infos, and ``terminal`` true only when the episode reached a terminal state
of the MDP (false when the time limit cut it).
"""

from harness.demos.checks import validate
from harness.demos.errors import DatasetError
from harness.demos.files import DestinationError, load, read_env_name, save
from harness.demos.importers import UnsafeImportWarning, from_imitation, from_minari
from harness.demos.meta import FORMAT, FORMAT_VERSION, META_FILE, TRAJECTORIES_DIR
from harness.demos.sampling import episode_seeds, generate, policy_seed, replay, rollouts

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "META_FILE",
    "TRAJECTORIES_DIR",
    "DatasetError",
    "DestinationError",
    "UnsafeImportWarning",
    "episode_seeds",
    "from_imitation",
    "from_minari",
    "generate",
    "load",
    "policy_seed",
    "read_env_name",
    "replay",
    "rollouts",
    "save",
    "validate",
]
