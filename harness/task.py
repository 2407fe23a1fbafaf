"""What a learner is told about the environment it imitates."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import gymnasium as gym

from harness.features import FeatureMap

EpisodeEnd = Literal["success", "failure", "horizon"]


@dataclass(frozen=True)
class Task:
    """The learner's view of one benchmark environment.

    Attributes:
        env: Registry name of the environment (``"mountaincar"``).
        observation_space: Observation space of one agent.
        action_space: Action space of one agent.
        horizon: Maximum episode length in steps.
        features: The environment's default state feature map for linear
            learners (unfitted), or ``None`` when it has none.
        env_step_budget: Most environment steps an interactive learner may take.
        make_env: Builds a fresh single-agent Gymnasium environment with the
            time limit applied, for learners that interact.
        episode_end: What ends an episode early: reaching the goal
            (``"success"``, MountainCar), failing (``"failure"``, CartPole), or
            nothing but the horizon. Apprenticeship learners shift rewards by it.

    """

    env: str
    observation_space: gym.Space
    action_space: gym.Space
    horizon: int
    features: FeatureMap | None
    env_step_budget: int
    make_env: Callable[[], gym.Env]
    episode_end: EpisodeEnd = "horizon"
