"""Measuring the reference returns that normalize every score.

``R_random`` is the mean return of the uniform random policy and ``R_expert``
that of the greedy expert, both measured with :func:`harness.evaluation.evaluate`
(one seeded environment, consecutive episodes). The results live in the
package data file ``harness/envs/references.json``, which
:attr:`harness.envs.spec.EnvSpec.reference` reads; ``harness expert
references`` re-measures and rewrites entries.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Mapping
from dataclasses import asdict
from importlib import resources
from pathlib import Path

import gymnasium as gym
import numpy as np

from harness.envs.spec import REFERENCES_FILE, EnvSpec, ReferenceReturns
from harness.policy import Policy


class UniformPolicy(Policy):
    """The uniform random policy over an action space (SB3 ``predict`` convention).

    Args:
        action_space: The space to sample from.
        seed: Seed of the sampling.

    """

    def __init__(self, action_space: gym.Space, seed: int = 0) -> None:
        super().__init__()
        self.action_space = action_space
        self.action_space.seed(seed)

    def sample(self, observations: np.ndarray) -> np.ndarray:
        """Return one action per observation drawn by the space's own sampler."""
        return np.stack([self.action_space.sample() for _ in range(len(observations))])

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        """Return sampled actions: a random policy has no greedy action."""
        return self.sample(observations)


def measure(spec: EnvSpec, *, episodes: int = 100, seed: int = 0) -> ReferenceReturns:
    """Measure the random and greedy-expert returns of ``spec`` over ``episodes`` episodes.

    Args:
        spec: The environment.
        episodes: Episodes per policy.
        seed: Seed of the environment resets, the random policy and the expert.

    """
    from harness.evaluation import evaluate

    _, action_space = spec.spaces
    # A copy of the space: seeding the cached one would change other users' draws.
    uniform = UniformPolicy(copy.deepcopy(action_space), seed)
    random = evaluate(uniform, spec, episodes=episodes, seed=seed)
    expert = evaluate(
        spec.load_expert(seed), spec, episodes=episodes, seed=seed, deterministic=True
    )
    return ReferenceReturns(
        random=round(float(random.returns.mean()), 3),
        expert=round(float(expert.returns.mean()), 3),
        episodes=episodes,
        seed=seed,
        random_std=round(float(random.returns.std()), 3),
        expert_std=round(float(expert.returns.std()), 3),
    )


def references_path() -> Path:
    """Return the package data file of the built-in environments' reference returns."""
    return Path(str(resources.files("harness.envs").joinpath(REFERENCES_FILE)))


def write(entries: Mapping[str, ReferenceReturns], path: Path | None = None) -> Path:
    """Merge ``entries`` into the references file (other environments' entries stay).

    Args:
        entries: Reference returns by environment name.
        path: The file; the package data file by default.

    Returns:
        The file written.

    """
    path = path or references_path()
    table = json.loads(path.read_text()) if path.is_file() else {}
    table.update({name: asdict(ref) for name, ref in entries.items()})
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(dict(sorted(table.items())), indent=2) + "\n")
    tmp.replace(path)
    return path
