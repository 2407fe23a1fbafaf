"""The suite format: a sweep described in a TOML file or by flags, parsed and checked.

Suite file format
-----------------
A suite is a TOML file. Shipped suites live in ``harness/suites/NAME.toml``
and are found by name (``harness run --suite quick``); any other file is
given by path. Every key except ``name`` and ``envs`` is optional::

    name = "example"                  # recorded in every row (column `suite`); letters,
                                      # digits, '.', '_', '-' (it names files)
    description = "One line."
    envs = ["gridworld", "cartpole"]  # registry names (`harness list`)
    corruptions = ["action-flip", "step-noise"]
    n_clean = 10                      # clean demonstrations per job; an int or a list
    n_corrupted = [0, 2, 4]           # corrupted demonstrations added: the levels
    seeds = [0, 1, 2]                 # or a range: {start = 0, stop = 10}
    eval_episodes = 50                # episodes each learned policy is evaluated on
    env_step_budget = 0               # environment steps an interactive learner may take
    job_timeout = 600                 # seconds; a job running longer is recorded failed
    reference = "rment"               # learner the leaderboard compares with the others
                                      # (default: the first learner's registry name)
    control = false                   # true: also fit every learner, per env and seed, on
                                      # random-policy rollouts alone (the information-free
                                      # control: n_clean = 0, corruption `random`)
    control_rollouts = 10             # random rollouts of a control job

    # One table per learner; the table name is its label (column `label`).
    # `learner` is the registry name and defaults to the label; every other
    # key is an option of the learner (its `Options` dataclass field).
    [learners.fem]
    [learners.rment-m10]
    learner = "rment"
    M = 10                            # trust exactly 10 demonstrations

    # Options of a corruption, by registry name (`harness describe step-noise`).
    [corruption_options.step-noise]
    p = 0.3

    # Per-environment overrides of any grid key above: corruptions, n_clean,
    # n_corrupted, seeds, eval_episodes, env_step_budget, control,
    # control_rollouts, corruption_options (merged key by key) and learners
    # (a list of labels defined above).
    [env_settings.cartpole]
    env_step_budget = 100000
    learners = ["fem"]

``learners`` may also be a plain list of registry names
(``learners = ["bc", "fem"]``), each with default options.

With ``control = true`` the leaderboard shows each learner's control score and,
for every cell, its "value from demonstrations" (the cell's score minus the
learner's control score on that environment): the part of a score that the
demonstrations earned rather than the task gave away. Without it a suite's jobs
and their keys are exactly those of a suite that never had the key.

How a parsed suite becomes jobs, and what a job's key is, is in
:mod:`harness.sweep.jobs`; shipped suites are found by :mod:`harness.sweep.suites`.
"""

from __future__ import annotations

import difflib
import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from harness.names import NAME_HINT, is_safe_name
from harness.sweep.jobs import Grid, Job, LearnerEntry, SpecError, expand_jobs

_GRID_DEFAULTS: dict[str, Any] = {
    "corruptions": [],
    "n_clean": 10,
    "n_corrupted": [0],
    "seeds": [0],
    "eval_episodes": 50,
    "env_step_budget": 0,
    "corruption_options": {},
    "control": False,
    "control_rollouts": 10,
}
_TOP_ONLY = {
    "name",
    "description",
    "envs",
    "learners",
    "reference",
    "job_timeout",
    "env_settings",
}
_ENV_KEYS = set(_GRID_DEFAULTS) | {"learners"}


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
    grids: Mapping[str, Grid]

    @property
    def reference(self) -> str:
        """Registry name of the learner the leaderboard compares with every other one.

        The suite's ``reference`` key, else its first learner.
        """
        return self.raw.get("reference") or self.learners[0].learner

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

    def select_learners(self, labels: Iterable[str]) -> SweepSpec:
        """Return the spec with only the learners ``labels``, each with its suite options.

        A label the suite does not have adds that registry name with default
        options, so ``harness run --suite paper --learners rment-m10`` runs the
        suite's ``rment-m10`` (M = 10) and ``--learners bc,new`` adds ``new``.
        Per-environment learner lists keep the selected labels they name.
        """
        labels = list(labels)
        entries = {e.label: e for e in self.learners}
        raw = json.loads(json.dumps(self.raw))
        raw["learners"] = {
            label: (
                {"learner": entries[label].learner, **entries[label].options}
                if label in entries
                else {"learner": label}
            )
            for label in labels
        }
        for settings in raw.get("env_settings", {}).values():
            if "learners" in settings:
                settings["learners"] = [lab for lab in settings["learners"] if lab in labels]
        if raw.get("reference") not in {table["learner"] for table in raw["learners"].values()}:
            raw.pop("reference", None)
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
        """Return every job of the suite (see :func:`harness.sweep.jobs.expand_jobs`)."""
        return expand_jobs(self.name, self.envs, self.grids, self.source)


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


def _boolean(value: Any, key: str, where: str) -> bool:
    if not isinstance(value, bool):
        raise SpecError(f"{where}: '{key}' must be true or false, got {value!r}.")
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


def _parse_grid(raw: Mapping[str, Any], learners: tuple[LearnerEntry, ...], where: str) -> Grid:
    settings = {**_GRID_DEFAULTS, **raw}
    grid = Grid(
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
        control=_boolean(settings["control"], "control", where),
        control_rollouts=_positive_int(
            settings["control_rollouts"], "control_rollouts", where, minimum=1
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
    reference = raw.get("reference")
    if reference is not None and reference not in {e.learner for e in learners}:
        raise SpecError(
            f"{source}: 'reference' must be the registry name of one of the suite's learners "
            f"({', '.join(sorted({e.learner for e in learners}))}), got {reference!r}."
        )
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
