"""Measuring, storing and checking the reference returns that normalize every score.

``R_random`` is the mean return of the uniform random policy and ``R_expert``
that of the greedy expert, both measured with :func:`harness.evaluation.evaluate`
(one seeded environment, consecutive episodes).

File format
-----------
Each environment's references live in the package data file ``references.json``
of its spec's ``reference_package`` (``harness.envs`` for the built-ins; a
plugin names its own package and ships the file as package data), which
:attr:`harness.envs.spec.EnvSpec.reference` reads. The file is one JSON object
keyed by environment name::

    {
      "my-env": {
        "random": -24.48,        # mean return of the uniform random policy
        "expert": -8.0,          # mean return of the greedy expert
        "episodes": 100,         # episodes each mean was measured over
        "seed": 0,               # seed of the measurement
        "random_std": 3.1,       # optional: standard deviations of the returns
        "expert_std": 0.0
      }
    }

(without the comments: they are not JSON). The keys are the fields of
:class:`~harness.envs.spec.ReferenceReturns`. ``harness expert references --env
NAME`` measures the entry and merges it into that file, keeping the other
environments' entries. An environment without an entry still runs, but its
normalized scores are missing; :func:`harness.cli.warnings.warn_missing` and
:func:`warn_unnormalized` say so where scores are made and reported.
"""

from __future__ import annotations

import copy
import json
import math
import sys
from collections.abc import Iterable, Mapping
from dataclasses import asdict, fields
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


def references_path(spec: EnvSpec | None = None) -> Path:
    """Return the references file of ``spec``'s reference package (the built-ins' by default).

    Raises:
        ValueError: The package is not a folder on disk (e.g. inside a zip), so
            the file cannot be written there.

    """
    package = "harness.envs" if spec is None else spec.reference_package
    folder = resources.files(package)
    if not isinstance(folder, Path):
        raise ValueError(
            f"The reference package '{package}' of environment '{spec.name if spec else package}' "
            f"is not a folder on disk, so its {REFERENCES_FILE} cannot be written; give --out."
        )
    return folder / REFERENCES_FILE


def read(path: Path) -> dict[str, ReferenceReturns]:
    """Read a references file, checking it against the documented format.

    Raises:
        ValueError: It is not a JSON object of entries with the fields of
            :class:`~harness.envs.spec.ReferenceReturns`; the message names the
            file, the environment and the field.

    """
    table = json.loads(path.read_text())
    if not isinstance(table, dict):
        raise ValueError(f"{path}: expected a JSON object keyed by environment name.")
    known = {f.name for f in fields(ReferenceReturns)}
    entries = {}
    for name, entry in table.items():
        if not isinstance(entry, dict):
            raise ValueError(f"{path}: the entry of '{name}' is not a JSON object.")
        unknown = sorted(set(entry) - known)
        missing = sorted({"random", "expert", "episodes", "seed"} - set(entry))
        if unknown or missing:
            raise ValueError(
                f"{path}: the entry of '{name}' "
                + (f"has unknown field(s) {', '.join(unknown)}" if unknown else "")
                + (" and " if unknown and missing else "")
                + (f"lacks field(s) {', '.join(missing)}" if missing else "")
                + f"; the fields are {', '.join(sorted(known))}."
            )
        entries[name] = ReferenceReturns(**entry)
    return entries


def write(entries: Mapping[str, ReferenceReturns], path: Path | None = None) -> Path:
    """Merge ``entries`` into a references file (other environments' entries stay).

    Args:
        entries: Reference returns by environment name.
        path: The file; the built-in environments' package data file by default.

    Returns:
        The file written.

    """
    path = path or references_path()
    table = {name: asdict(ref) for name, ref in read(path).items()} if path.is_file() else {}
    table.update({name: asdict(ref) for name, ref in entries.items()})
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(dict(sorted(table.items())), indent=2) + "\n")
    tmp.replace(path)
    return path


def missing_message(env: str, where: str) -> str:
    """Return the warning for an environment without reference returns (``where``: why)."""
    return (
        f"warning: environment '{env}' has no reference returns ({where}), so its normalized "
        f"scores are missing; measure them with `harness expert references --env {env}`."
    )


def _is_number(value: object) -> bool:
    try:
        return not math.isnan(float(value))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False


def warn_unnormalized(rows: Iterable[Mapping[str, object]]) -> list[str]:
    """Print a warning to stderr for each environment none of whose ok rows has a normalized return.

    Args:
        rows: Raw result rows (from a store or a CSV export: ``env``,
            ``status`` and ``normalized_return``, empty or ``None`` when missing).

    Returns:
        The environments warned about.

    """
    ok = [row for row in rows if row.get("status") == "ok"]
    normalized = {str(row["env"]) for row in ok if _is_number(row.get("normalized_return"))}
    warned = sorted({str(row["env"]) for row in ok} - normalized)
    for env in warned:
        print(missing_message(env, "the rows carry raw returns only"), file=sys.stderr)
    return warned
