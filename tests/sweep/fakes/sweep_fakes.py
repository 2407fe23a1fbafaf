"""Learners for the sweep tests, installed as the distribution ``sweep-fakes``.

The sweep tests copy this module beside a ``sweep_fakes-1.0.dist-info`` folder
whose ``entry_points.txt`` registers :class:`FakeLearner` as ``sweep-fake``, so
worker processes discover it through entry points like any plugin.
"""

from __future__ import annotations

import os
import signal
import time
from dataclasses import dataclass
from typing import Literal

import numpy as np

from harness.learner import FitResult, Learner


@dataclass(frozen=True)
class FakeOptions:
    """Options of the fake learner.

    Attributes:
        mode: ``ok`` fits; ``raise`` raises; ``hang`` sleeps for an hour;
            ``die`` kills its own process with SIGKILL.
        sleep: Seconds to sleep before fitting (a slow job).
        env_steps: Environment steps to report.
        only_seed: Apply ``mode`` only to the job of this seed (fit normally otherwise).
    """

    mode: Literal["ok", "raise", "hang", "die"] = "ok"
    sleep: float = 0.0
    env_steps: int = 0
    only_seed: int | None = None


class TablePolicy:
    """Greedy lookup of the action of each discrete observation."""

    def __init__(self, table: np.ndarray) -> None:
        self.table = table

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        return self.table[np.asarray(observation, dtype=np.int64).reshape(-1)], state


class FakeLearner(Learner):
    """Majority action per state, with random tie-breaks; weights = agreement with it."""

    Options = FakeOptions

    def _fit(self, demos, task, *, seed):
        mode = self.options.mode
        if self.options.only_seed not in (None, seed):
            mode = "ok"
        if mode == "raise":
            raise RuntimeError("fake learner failed on purpose")
        if mode == "hang":
            time.sleep(3600)
        if mode == "die":
            os.kill(os.getpid(), signal.SIGKILL)
        time.sleep(self.options.sleep)
        n_states, n_actions = task.observation_space.n, task.action_space.n
        counts = np.zeros((n_states, n_actions))
        for trajectory in demos:
            np.add.at(counts, (trajectory.obs[:-1].astype(int), trajectory.acts.astype(int)), 1)
        # The seed decides ties, so different seeds give different policies.
        noise = np.random.default_rng(seed).random(counts.shape) * 1e-3
        table = np.argmax(counts + noise, axis=1)
        weights = np.array(
            [np.mean(table[t.obs[:-1].astype(int)] == t.acts) for t in demos], dtype=np.float64
        )
        weights[weights < 0.5] = 0.0
        return FitResult(
            policy=TablePolicy(table),
            env_steps=self.options.env_steps,
            weights=weights,
            diagnostics={"states_seen": int((counts.sum(axis=1) > 0).sum())},
        )
