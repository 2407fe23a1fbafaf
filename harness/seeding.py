"""Seeds derived from seeds: every random choice of the harness, reproducible and independent.

A dataset sampled with ``seed`` starts episode ``i`` of ``n`` from
``env.reset(seed=episode_seeds(seed, n)[i])`` and draws the expert's actions
from ``load_expert(policy_seed(seed))``; corruptions and other consumers take
independent streams with :func:`derive_seed`.
"""

from __future__ import annotations

import zlib

import numpy as np


def episode_seeds(seed: int, n: int) -> list[int]:
    """Return the reset seeds of the ``n`` episodes sampled with ``seed``."""
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[1])
    return [int(s) for s in rng.integers(0, 2**31, size=n)]


def policy_seed(seed: int) -> int:
    """Return the seed handed to the expert factory when sampling with ``seed``."""
    return int(np.random.SeedSequence(seed).spawn(2)[0].generate_state(1)[0])


def derive_seed(seed: int, *tags: str) -> int:
    """Return a 32-bit seed determined by ``seed`` and ``tags``, independent across tags.

    Args:
        seed: A non-negative integer seed.
        tags: Names of the purpose the seed is for (``"targets"``, a corruption name).

    """
    words = [zlib.crc32(tag.encode()) for tag in tags]
    return int(np.random.SeedSequence([seed, *words]).generate_state(1)[0])
