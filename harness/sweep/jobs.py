"""Sweep jobs: what one job is, and the expansion of a parsed suite into its jobs.

A sweep is the cross product environment x learner x corruption x level x
seed. Each point is a :class:`Job`; every learner of one cell (same env,
corruption, counts and seed) sees the same demonstrations, so comparisons
between learners are paired.

The job at ``n_corrupted = 0`` is the same for every corruption, so it is made
once with ``corruption = "none"`` (:data:`NO_CORRUPTION`, and empty options); a
leaderboard uses that row as the zero level of every corruption. A job's key is
a hash of everything that determines its numbers (suite name, env, label,
learner and the options given, corruption and its options, the counts, the
seed, the evaluation episodes and the step budget), so rerunning a sweep skips
the jobs already in the store and editing one setting reruns only the jobs it
changes. Options given as strings (``--opt fem.lr=1e-3``) are converted to the
option types first, so they key the same as the TOML value ``lr = 0.001``.

A suite with ``control = true`` also gets, per environment, learner and seed,
one *control* job: the learner fitted on demonstrations that carry no
information about the task, ``control_rollouts`` rollouts of the uniform random
policy and no clean demonstration. It is an ordinary job of the ``random``
corruption (:data:`CONTROL_CORRUPTION`) with ``n_clean = 0``, so its key and its
row need no field that other jobs lack, and since a suite's ``n_clean`` is at
least 1, ``n_clean = 0`` marks a control (:func:`is_control`). Its rollouts are
the ones the ``random`` corruption adds at the same seed and count.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from harness.options import OptionError, build_options, options_as_dict

#: Corruption name of the jobs without corrupted demonstrations (the zero level).
NO_CORRUPTION = "none"
#: Corruption whose rollouts make a control job's demonstrations.
CONTROL_CORRUPTION = "random"
#: Added to a job's seed to seed evaluation, so evaluation episodes do not
#: start where the demonstrations did.
EVAL_SEED_OFFSET = 10_000


class SpecError(ValueError):
    """A suite file or flag that does not describe a valid sweep."""


def is_control(corruption: str, n_clean: int) -> bool:
    """Whether a job (or its row) is an information-free control: random rollouts, no clean one."""
    return n_clean == 0 and corruption == CONTROL_CORRUPTION


@dataclass(frozen=True)
class LearnerEntry:
    """One learner of a sweep.

    Attributes:
        label: Name of this configuration in results (``"rment-strong"``).
        learner: Registry name of the learner (``"rment"``).
        options: Option overrides, as given (defaults fill the rest).

    """

    label: str
    learner: str
    options: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Job:
    """One unit of a sweep: fit one learner on one dataset and evaluate it.

    Attributes:
        suite: Name of the suite the job belongs to.
        env: Registry name of the environment.
        label: Label of the learner configuration.
        learner: Registry name of the learner.
        learner_options: Option overrides, converted to the option types.
        corruption: Registry name of the corruption, ``"none"`` at level 0.
        corruption_options: Option overrides of the corruption.
        n_clean: Clean demonstrations.
        n_corrupted: Corrupted demonstrations added to them.
        seed: Seed of the demonstrations, the corruption and the fit.
        eval_episodes: Evaluation episodes.
        env_step_budget: Environment steps an interactive learner may take.

    """

    suite: str
    env: str
    label: str
    learner: str
    learner_options: Mapping[str, Any]
    corruption: str
    corruption_options: Mapping[str, Any]
    n_clean: int
    n_corrupted: int
    seed: int
    eval_episodes: int
    env_step_budget: int

    @property
    def key(self) -> str:
        """A stable 16-hex-digit hash of everything that determines the job's numbers."""
        fields = {name: getattr(self, name) for name in self.__dataclass_fields__}
        canonical = json.dumps(fields, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canonical.encode()).hexdigest()[:16]

    @property
    def share(self) -> float:
        """Share of corrupted demonstrations, ``n_corrupted / (n_clean + n_corrupted)``."""
        return self.n_corrupted / (self.n_clean + self.n_corrupted)

    @property
    def eval_seed(self) -> int:
        """Seed of the evaluation episodes."""
        return self.seed + EVAL_SEED_OFFSET

    @property
    def is_control(self) -> bool:
        """Whether this is an information-free control job (see the module docstring)."""
        return is_control(self.corruption, self.n_clean)

    def describe(self) -> str:
        """Return a short human description, e.g. ``gridworld fem action-flip 2+10 seed 0``."""
        if self.is_control:
            return f"{self.env} {self.label} control ({self.n_corrupted} random) seed {self.seed}"
        return (
            f"{self.env} {self.label} {self.corruption} "
            f"{self.n_corrupted}+{self.n_clean} seed {self.seed}"
        )


@dataclass(frozen=True)
class Grid:
    """The grid of one environment of a suite: what its jobs vary over (see the suite format)."""

    learners: tuple[LearnerEntry, ...]
    corruptions: tuple[str, ...]
    corruption_options: Mapping[str, Mapping[str, Any]]
    n_clean: tuple[int, ...]
    n_corrupted: tuple[int, ...]
    seeds: tuple[int, ...]
    eval_episodes: int
    env_step_budget: int
    control: bool
    control_rollouts: int


def expand_jobs(
    suite: str, envs: tuple[str, ...], grids: Mapping[str, Grid], source: str
) -> list[Job]:
    """Return every job of a parsed suite, in a stable order, after checking names and options.

    The order is seed-major (all of seed 0 first), so an interrupted sweep
    leaves complete tables for the first seeds.

    Args:
        suite: The suite's name, recorded in every job.
        envs: The environments, in suite order.
        grids: Each environment's grid.
        source: Where the suite came from; starts every error message.

    Raises:
        SpecError: An environment, learner or corruption is not registered,
            or an option does not exist or does not convert.

    """
    from harness import plugins

    for env in envs:
        _check(lambda env=env: plugins.get_env(env), source)
    seeds = sorted({s for grid in grids.values() for s in grid.seeds})
    jobs: dict[str, Job] = {}
    for seed in seeds:
        for env in envs:
            grid = grids[env]
            if seed not in grid.seeds:
                continue
            for job in _cell_jobs(suite, env, grid, seed, source):
                jobs.setdefault(job.key, job)
    return list(jobs.values())


def _cell_jobs(suite: str, env: str, grid: Grid, seed: int, source: str) -> Iterable[Job]:
    from harness import plugins

    learners = [
        (e, _canonical(plugins.learners, e.learner, e.options, f"learner '{e.label}'", source))
        for e in grid.learners
    ]
    for corruption in (NO_CORRUPTION, *grid.corruptions):
        if corruption == NO_CORRUPTION:
            levels, corruption_options = [0], {}
        else:
            levels = [n for n in grid.n_corrupted if n > 0]
            given = grid.corruption_options.get(corruption, {})
            owner = f"corruption '{corruption}'"
            corruption_options = _canonical(plugins.corruptions, corruption, given, owner, source)
        if corruption == NO_CORRUPTION and 0 not in grid.n_corrupted:
            continue
        for n_corrupted in levels:
            for n_clean in grid.n_clean:
                for entry, options in learners:
                    yield Job(
                        suite=suite,
                        env=env,
                        label=entry.label,
                        learner=entry.learner,
                        learner_options=options,
                        corruption=corruption,
                        corruption_options=corruption_options,
                        n_clean=n_clean,
                        n_corrupted=n_corrupted,
                        seed=seed,
                        eval_episodes=grid.eval_episodes,
                        env_step_budget=grid.env_step_budget,
                    )
    if not grid.control:
        return
    owner = f"corruption '{CONTROL_CORRUPTION}' (the control)"
    control_options = _canonical(plugins.corruptions, CONTROL_CORRUPTION, {}, owner, source)
    for entry, options in learners:
        yield Job(
            suite=suite,
            env=env,
            label=entry.label,
            learner=entry.learner,
            learner_options=options,
            corruption=CONTROL_CORRUPTION,
            corruption_options=control_options,
            n_clean=0,
            n_corrupted=grid.control_rollouts,
            seed=seed,
            eval_episodes=grid.eval_episodes,
            env_step_budget=grid.env_step_budget,
        )


def _check(call: Any, source: str) -> Any:
    from harness.registry import RegistryError

    try:
        return call()
    except (RegistryError, ValueError) as exc:
        raise SpecError(f"{source}: {exc}") from exc


def _canonical(registry: Any, name: str, given: Mapping[str, Any], owner: str, source: str):
    """Convert option overrides to the plugin's option types (so keys do not depend on spelling)."""
    cls = _check(lambda: registry.load(name), source)
    try:
        built = options_as_dict(build_options(cls.Options, given, owner=owner))
    except OptionError as exc:
        raise SpecError(f"{source}: {exc}") from exc
    return {key: built[key] for key in sorted(given)}
