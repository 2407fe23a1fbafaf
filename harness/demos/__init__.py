"""Demonstration datasets: sampling them from a policy, and their files on disk.

Sampling. :func:`rollouts` runs any policy with the stable-baselines3
``predict`` convention in a registered environment; :func:`generate` samples
the environment's expert. Episode ``i`` starts from ``env.reset(seed=s_i)``
with ``s_i = episode_seeds(seed, n)[i]``, and every environment here is a
deterministic function of its reset seed and the actions, so each trajectory
can be replayed (:func:`replay`) from its seed and actions alone. The seeds are
drawn sequentially, so the first ``k`` episodes of ``n`` are the same for every
``n >= k``.

Trajectory conventions: imitation ``TrajectoryWithRew`` with observations
``(T + 1, *obs_shape)``, actions ``(T, *act_shape)``, float64 rewards ``(T,)``,
no infos, and ``terminal`` true when the episode ended in a terminal state of
the MDP and false when the time limit cut it.

Files. A dataset directory holds::

    DIR/trajectories/   imitation's ``serialize.save`` format (HuggingFace datasets)
    DIR/meta.json       env, seed, corrupted labels, sources, info, harness version,
                        array dtypes and the SHA-256 of every trajectory file

:func:`save` writes a temporary sibling directory and renames it into place, so
``DIR`` is either complete or absent, and refuses to replace an existing
directory unless asked. :func:`load` validates everything and raises
:class:`DatasetError`, naming the file, the trajectory and the field. The same
demonstrations give byte-identical files.
"""

from harness.demos.files import (
    FORMAT,
    FORMAT_VERSION,
    META_FILE,
    TRAJECTORIES_DIR,
    DatasetError,
    load,
    save,
    validate,
)
from harness.demos.importers import from_imitation, from_minari
from harness.demos.sampling import episode_seeds, generate, policy_seed, replay, rollouts

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "META_FILE",
    "TRAJECTORIES_DIR",
    "DatasetError",
    "episode_seeds",
    "from_imitation",
    "from_minari",
    "generate",
    "load",
    "policy_seed",
    "replay",
    "rollouts",
    "save",
    "validate",
]
