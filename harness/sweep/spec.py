"""Sweep specifications: which jobs a sweep runs, read from a suite TOML file or flags.

A sweep is the cross product environment x learner x corruption x level x
seed. Each point is a :class:`Job`; every learner of one cell (same env,
corruption, counts and seed) sees the same demonstrations, so comparisons
between learners are paired.

Suite file format
-----------------
A suite is a TOML file. Shipped suites live in ``harness/suites/NAME.toml``
and are found by name (``harness run --suite quick``); any other file is
given by path. Every key except ``name`` and ``envs`` is optional::

    name = "example"                  # recorded in every row (column `suite`); letters,
                                      # digits, '.', '_', '-' (it names files)
    description = "One line."
    envs = ["gridworld", "cartpole"]  # registry names (`harness list`)
    corruptions = ["action-flip", "random"]
    n_clean = 10                      # clean demonstrations per job; an int or a list
    n_corrupted = [0, 2, 4]           # corrupted demonstrations added: the levels
    seeds = [0, 1, 2]                 # or a range: {start = 0, stop = 10}
    eval_episodes = 50                # episodes each learned policy is evaluated on
    env_step_budget = 0               # environment steps an interactive learner may take
    job_timeout = 600                 # seconds; a job running longer is recorded failed

    # One table per learner; the table name is its label (column `label`).
    # `learner` is the registry name and defaults to the label; every other
    # key is an option of the learner (its `Options` dataclass field).
    [learners.fem]
    [learners.rment-strong]
    learner = "rment"
    lam = 0.5

    # Options of a corruption, by registry name.
    [corruption_options.action-flip]
    rate = 0.5

    # Per-environment overrides of any grid key above: corruptions, n_clean,
    # n_corrupted, seeds, eval_episodes, env_step_budget, corruption_options
    # (merged key by key) and learners (a list of labels defined above).
    [env_settings.cartpole]
    env_step_budget = 100000
    learners = ["fem"]

``learners`` may also be a plain list of registry names
(``learners = ["bc", "fem"]``), each with default options.

Jobs and their keys
-------------------
The job at ``n_corrupted = 0`` is the same for every corruption, so it is made
once with ``corruption = "none"`` (and empty options); a leaderboard uses that
row as the zero level of every corruption. A job's key is a hash of
everything that determines its numbers (suite name, env, label, learner and
the options given, corruption and its options, the counts, the seed, the
evaluation episodes and the step budget), so rerunning a sweep skips the jobs
already in the store and editing one setting reruns only the jobs it changes.
Options given as strings (``--opt fem.lr=1e-3``) are converted to the option
types first, so they key the same as the TOML value ``lr = 0.001``.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from harness.names import NAME_HINT, is_safe_name
from harness.options import OptionError, build_options, options_as_dict

#: Corruption name of the jobs without corrupted demonstrations.
NO_CORRUPTION = "none"
#: Directory of the shipped suites inside the ``harness`` package.
SUITES_DIR = "suites"
#: Added to a job's seed to seed evaluation, so evaluation episodes do not
#: start where the demonstrations did.
EVAL_SEED_OFFSET = 10_000

_GRID_DEFAULTS: dict[str, Any] = {
    "corruptions": [],
    "n_clean": 10,
    "n_corrupted": [0],
    "seeds": [0],
    "eval_episodes": 50,
    "env_step_budget": 0,
    "corruption_options": {},
}
_TOP_ONLY = {"name", "description", "envs", "learners", "job_timeout", "env_settings"}
_ENV_KEYS = set(_GRID_DEFAULTS) | {"learners"}


class SpecError(ValueError):
    """A suite file or flag that does not describe a valid sweep."""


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

    def describe(self) -> str:
        """Return a short human description, e.g. ``gridworld fem action-flip 2+10 seed 0``."""
        return (
            f"{self.env} {self.label} {self.corruption} "
            f"{self.n_corrupted}+{self.n_clean} seed {self.seed}"
        )


@dataclass(frozen=True)
class _Grid:
    learners: tuple[LearnerEntry, ...]
    corruptions: tuple[str, ...]
    corruption_options: Mapping[str, Mapping[str, Any]]
    n_clean: tuple[int, ...]
    n_corrupted: tuple[int, ...]
    seeds: tuple[int, ...]
    eval_episodes: int
    env_step_budget: int


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep: the suite's settings and, through :meth:`jobs`, its jobs.

    Attributes:
        name: Suite name, recorded in every row.
        description: One line.
        envs: Registry names of the environments.
        job_timeout: Seconds after which a running job is recorded failed, or ``None``.
        source: Where the spec came from (a file path, or ``"flags"``).
        raw: The mapping it was parsed from; :meth:`override` edits it and parses again.

    """

    name: str
    description: str
    envs: tuple[str, ...]
    job_timeout: float | None
    source: str
    raw: Mapping[str, Any]
    grids: Mapping[str, _Grid]

    @property
    def learners(self) -> tuple[LearnerEntry, ...]:
        """The learners of the suite (top level, before per-env selection)."""
        return _parse_learners(self.raw.get("learners", []), self.source)

    def override(self, **changes: Any) -> SweepSpec:
        """Return the spec with top-level keys replaced, e.g. ``override(seeds=[0])``.

        A replaced grid key also replaces that key in every ``env_settings``
        table, so a flag wins everywhere; replacing ``envs`` drops the settings
        of the environments left out. A value of ``None`` leaves a key as is.
        """
        raw = json.loads(json.dumps(self.raw))
        changes = {k: v for k, v in changes.items() if v is not None}
        for key, value in changes.items():
            raw[key] = value
            for settings in raw.get("env_settings", {}).values():
                settings.pop(key, None)
        if "envs" in changes and "env_settings" in raw:
            raw["env_settings"] = {
                env: settings
                for env, settings in raw["env_settings"].items()
                if env in changes["envs"]
            }
        return spec_from_mapping(raw, source=self.source)

    def with_options(self, learner_options: Mapping[str, Mapping[str, Any]]) -> SweepSpec:
        """Return the spec with option overrides merged into learners by label.

        Args:
            learner_options: ``{label: {option: value}}``; a label the suite
                does not have adds that registry name as a learner.

        """
        entries = {e.label: e for e in self.learners}
        tables: dict[str, dict[str, Any]] = {
            e.label: {"learner": e.learner, **e.options} for e in entries.values()
        }
        for label, options in learner_options.items():
            tables.setdefault(label, {"learner": label}).update(options)
        raw = json.loads(json.dumps(self.raw))
        raw["learners"] = tables
        return spec_from_mapping(raw, source=self.source)

    def jobs(self) -> list[Job]:
        """Return every job, in a stable order, after checking names and options.

        The order is seed-major (all of seed 0 first), so an interrupted sweep
        leaves complete tables for the first seeds.

        Raises:
            SpecError: An environment, learner or corruption is not registered,
                or an option does not exist or does not convert.

        """
        from harness import plugins

        for env in self.envs:
            _check(lambda env=env: plugins.get_env(env), self.source)
        seeds = sorted({s for grid in self.grids.values() for s in grid.seeds})
        jobs: dict[str, Job] = {}
        for seed in seeds:
            for env in self.envs:
                grid = self.grids[env]
                if seed not in grid.seeds:
                    continue
                for job in self._cell_jobs(env, grid, seed):
                    jobs.setdefault(job.key, job)
        return list(jobs.values())

    def _cell_jobs(self, env: str, grid: _Grid, seed: int) -> Iterable[Job]:
        from harness import plugins

        learners = [
            (e, _canonical(plugins.learners, e.learner, e.options, f"learner '{e.label}'", self))
            for e in grid.learners
        ]
        for corruption in (NO_CORRUPTION, *grid.corruptions):
            if corruption == NO_CORRUPTION:
                levels, corruption_options = [0], {}
            else:
                levels = [n for n in grid.n_corrupted if n > 0]
                given = grid.corruption_options.get(corruption, {})
                owner = f"corruption '{corruption}'"
                corruption_options = _canonical(plugins.corruptions, corruption, given, owner, self)
            if corruption == NO_CORRUPTION and 0 not in grid.n_corrupted:
                continue
            for n_corrupted in levels:
                for n_clean in grid.n_clean:
                    for entry, options in learners:
                        yield Job(
                            suite=self.name,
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


def _check(call: Any, source: str) -> Any:
    from harness.registry import RegistryError

    try:
        return call()
    except (RegistryError, ValueError) as exc:
        raise SpecError(f"{source}: {exc}") from exc


def _canonical(registry: Any, name: str, given: Mapping[str, Any], owner: str, spec: SweepSpec):
    """Convert option overrides to the plugin's option types (so keys do not depend on spelling)."""
    cls = _check(lambda: registry.load(name), spec.source)
    try:
        built = options_as_dict(build_options(cls.Options, given, owner=owner))
    except OptionError as exc:
        raise SpecError(f"{spec.source}: {exc}") from exc
    return {key: built[key] for key in sorted(given)}


# Parsing ---------------------------------------------------------------------------------


def _suggest(key: str, known: Iterable[str]) -> str:
    close = difflib.get_close_matches(key, list(known), n=1)
    return f" Did you mean '{close[0]}'?" if close else ""


def _int_list(value: Any, key: str, where: str, *, minimum: int) -> tuple[int, ...]:
    if isinstance(value, Mapping) and set(value) <= {"start", "stop", "step"} and "stop" in value:
        value = list(range(value.get("start", 0), value["stop"], value.get("step", 1)))
    if isinstance(value, int) and not isinstance(value, bool):
        value = [value]
    if (
        not isinstance(value, list)
        or not value
        or not all(isinstance(v, int) and not isinstance(v, bool) and v >= minimum for v in value)
    ):
        raise SpecError(
            f"{where}: '{key}' must be an integer >= {minimum} or a non-empty list of them, "
            f"got {value!r}."
        )
    return tuple(dict.fromkeys(value))


def _positive_int(value: Any, key: str, where: str, *, minimum: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
        raise SpecError(f"{where}: '{key}' must be an integer >= {minimum}, got {value!r}.")
    return value


def _names(value: Any, key: str, where: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        raise SpecError(f"{where}: '{key}' must be a list of names, got {value!r}.")
    return tuple(dict.fromkeys(value))


def _parse_learners(value: Any, where: str) -> tuple[LearnerEntry, ...]:
    if isinstance(value, list):
        return tuple(LearnerEntry(n, n) for n in _names(value, "learners", where))
    if not isinstance(value, Mapping):
        raise SpecError(f"{where}: 'learners' must be a list of names or tables, got {value!r}.")
    entries = []
    for label, table in value.items():
        if not isinstance(table, Mapping):
            raise SpecError(f"{where}: [learners.{label}] must be a table, got {table!r}.")
        options = dict(table)
        learner = options.pop("learner", label)
        if not isinstance(learner, str):
            raise SpecError(f"{where}: [learners.{label}] 'learner' must be a name.")
        entries.append(LearnerEntry(label, learner, options))
    return tuple(entries)


def _parse_corruption_options(value: Any, where: str) -> dict[str, dict[str, Any]]:
    if not isinstance(value, Mapping) or not all(isinstance(v, Mapping) for v in value.values()):
        raise SpecError(
            f"{where}: 'corruption_options' must hold one table per corruption, got {value!r}."
        )
    return {name: dict(options) for name, options in value.items()}


def _parse_grid(raw: Mapping[str, Any], learners: tuple[LearnerEntry, ...], where: str) -> _Grid:
    settings = {**_GRID_DEFAULTS, **raw}
    grid = _Grid(
        learners=learners,
        corruptions=_names(settings["corruptions"], "corruptions", where),
        corruption_options=_parse_corruption_options(settings["corruption_options"], where),
        n_clean=_int_list(settings["n_clean"], "n_clean", where, minimum=1),
        n_corrupted=_int_list(settings["n_corrupted"], "n_corrupted", where, minimum=0),
        seeds=_int_list(settings["seeds"], "seeds", where, minimum=0),
        eval_episodes=_positive_int(settings["eval_episodes"], "eval_episodes", where, minimum=1),
        env_step_budget=_positive_int(
            settings["env_step_budget"], "env_step_budget", where, minimum=0
        ),
    )
    if not grid.corruptions and any(n > 0 for n in grid.n_corrupted):
        raise SpecError(
            f"{where}: 'n_corrupted' has levels above 0 but 'corruptions' is empty; "
            f"name the corruptions or use n_corrupted = [0]."
        )
    return grid


def spec_from_mapping(raw: Mapping[str, Any], *, source: str = "flags") -> SweepSpec:
    """Parse a suite given as a mapping (a TOML file's content, or built from flags).

    Args:
        raw: The suite's keys (see the module docstring).
        source: Where it came from; starts every error message.

    Raises:
        SpecError: A key is unknown, missing or of the wrong type.

    """
    known = _TOP_ONLY | set(_GRID_DEFAULTS)
    for key in raw:
        if key not in known:
            raise SpecError(f"{source}: unknown key '{key}'.{_suggest(key, known)}")
    for key in ("name", "envs"):
        if key not in raw:
            raise SpecError(f"{source}: missing key '{key}'.")
    name = raw["name"]
    if not is_safe_name(name):
        # The name becomes results/NAME.sqlite and leaderboards/NAME.
        raise SpecError(f"{source}: 'name' is {name!r}, which is not a valid name ({NAME_HINT}).")
    envs = _names(raw["envs"], "envs", source)
    if not envs:
        raise SpecError(f"{source}: 'envs' is empty.")
    learners = _parse_learners(raw.get("learners", []), source)
    if not learners:
        raise SpecError(f"{source}: no learners; add [learners.NAME] tables or --learners.")
    timeout = raw.get("job_timeout")
    if timeout is not None and (
        isinstance(timeout, bool) or not isinstance(timeout, int | float) or timeout <= 0
    ):
        raise SpecError(f"{source}: 'job_timeout' must be a positive number, got {timeout!r}.")
    top = {k: v for k, v in raw.items() if k in _GRID_DEFAULTS}
    settings = raw.get("env_settings", {})
    if not isinstance(settings, Mapping):
        raise SpecError(f"{source}: 'env_settings' must hold one table per environment.")
    for env in settings:
        if env not in envs:
            raise SpecError(
                f"{source}: [env_settings.{env}] names an environment not in 'envs' "
                f"{list(envs)}.{_suggest(env, envs)}"
            )
    by_label = {e.label: e for e in learners}
    grids = {}
    for env in envs:
        where = f"{source} [env_settings.{env}]"
        own = dict(settings.get(env, {}))
        for key in own:
            if key not in _ENV_KEYS:
                raise SpecError(f"{where}: unknown key '{key}'.{_suggest(key, _ENV_KEYS)}")
        chosen = learners
        if "learners" in own:
            labels = _names(own.pop("learners"), "learners", where)
            for label in labels:
                if label not in by_label:
                    raise SpecError(
                        f"{where}: no learner labelled '{label}'.{_suggest(label, by_label)}"
                    )
            chosen = tuple(by_label[label] for label in labels)
        if "corruption_options" in own:
            merged = _parse_corruption_options(top.get("corruption_options", {}), source)
            for corruption, options in _parse_corruption_options(
                own["corruption_options"], where
            ).items():
                merged[corruption] = {**merged.get(corruption, {}), **options}
            own["corruption_options"] = merged
        grids[env] = _parse_grid({**top, **own}, chosen, where)
    description = raw.get("description", "")
    if not isinstance(description, str):
        raise SpecError(f"{source}: 'description' must be a string.")
    return SweepSpec(
        name=name,
        description=description,
        envs=envs,
        job_timeout=None if timeout is None else float(timeout),
        source=source,
        raw=dict(raw),
        grids=grids,
    )


# Finding suites ---------------------------------------------------------------------------


def list_suites() -> list[str]:
    """Return the names of the suites shipped in ``harness/suites/``."""
    folder = resources.files("harness").joinpath(SUITES_DIR)
    if not folder.is_dir():
        return []
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_suite(name_or_path: str | Path) -> SweepSpec:
    """Read a suite: a shipped one by name (``"quick"``) or a TOML file by path.

    Raises:
        SpecError: No such suite or file, invalid TOML, or an invalid suite.

    """
    text_path = str(name_or_path)
    path = Path(text_path)
    if path.suffix == ".toml" or path.exists() or "/" in text_path:
        if not path.is_file():
            raise SpecError(f"Suite file '{path}' does not exist.")
        source, text = str(path), path.read_text()
    else:
        shipped = resources.files("harness").joinpath(SUITES_DIR, f"{text_path}.toml")
        if not shipped.is_file():
            known = list_suites()
            raise SpecError(
                f"No suite named '{text_path}'.{_suggest(text_path, known)} "
                f"Shipped suites: {', '.join(known) or '(none)'}; or give a path to a .toml file."
            )
        source, text = f"suite '{text_path}' ({shipped})", shipped.read_text()
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{source}: invalid TOML: {exc}") from exc
    return spec_from_mapping(raw, source=source)
