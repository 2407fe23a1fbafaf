"""Demonstrations as the flat (observation, action) arrays the baselines train on."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np

if TYPE_CHECKING:  # imitation imports torch; keep this module light.
    from imitation.data.types import Trajectory

from harness.task import Task


def require_supported_spaces(task: Task, learner: str, *, box_actions: bool = False) -> int:
    """Check that ``task`` has spaces the baselines handle; return ``|A|`` or the action dimension.

    Args:
        task: The task to fit.
        learner: Learner name used in the error message.
        box_actions: Whether the learner also handles a bounded, flat ``Box``
            action space (a Gaussian policy); it then gets the action
            dimension back instead of ``|A|``.

    Raises:
        ValueError: The action space is not ``Discrete`` (nor, when allowed,
            a flat ``Box`` with finite bounds), or the observation space is
            neither a ``Box`` nor a ``Discrete`` space starting at 0.

    """
    obs_space, act_space = task.observation_space, task.action_space
    if box_actions and isinstance(act_space, gym.spaces.Box):
        if len(act_space.shape) != 1 or not act_space.is_bounded("both"):
            raise ValueError(
                f"{learner} needs a flat Box action space with finite bounds; "
                f"task '{task.env}' has {act_space}."
            )
    elif not isinstance(act_space, gym.spaces.Discrete) or int(act_space.start) != 0:
        raise ValueError(
            f"{learner} needs a Discrete action space starting at 0 (a softmax policy); "
            f"task '{task.env}' has {act_space}."
        )
    # SB3 one-hot encodes Discrete observations without subtracting `start`.
    discrete_ok = isinstance(obs_space, gym.spaces.Discrete) and int(obs_space.start) == 0
    if not (discrete_ok or isinstance(obs_space, gym.spaces.Box)):
        raise ValueError(
            f"{learner} needs a Box or Discrete (starting at 0) observation space; "
            f"task '{task.env}' has {obs_space}."
        )
    if box_actions and isinstance(act_space, gym.spaces.Box):
        return int(act_space.shape[0])
    return int(act_space.n)


def encode_observations(observations: np.ndarray, space: gym.Space) -> np.ndarray:
    """Return observations as float64 rows ``(N, d)``: one-hot for Discrete, flat for Box.

    This is the encoding stable-baselines3 feeds a network, so statistics
    computed on it standardize what the network sees.
    """
    obs = np.asarray(observations)
    if isinstance(space, gym.spaces.Discrete):
        idx = obs.reshape(-1).astype(np.int64)
        out = np.zeros((idx.size, int(space.n)))
        out[np.arange(idx.size), idx] = 1.0
        return out
    return obs.reshape(len(obs), -1).astype(np.float64)


def demo_transitions(
    demos: Sequence[Trajectory],
    task: Task,
    *,
    subsample: int,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Pool the (state, action) pairs of all demonstrations.

    Args:
        demos: Demonstrations, observations ``(T + 1, *obs_shape)`` and
            actions ``(T,)`` each (``(T, d)`` for a ``Box`` action space).
        task: The task, whose spaces the data must lie in.
        subsample: Keep every ``subsample``-th pair of each trajectory from a
            random offset in ``[0, subsample)`` (Ho et al. keep every 10th on
            CartPole and every 5th on MountainCar and Acrobot); 1 keeps all.
        rng: Draws the offsets.

    Returns:
        Observations ``(N, *obs_shape)`` and integer actions ``(N,)`` (float32
        actions ``(N, d)`` for a ``Box`` action space).

    Raises:
        ValueError: ``subsample < 1``, or a demonstration's action lies outside
            the action space (the message names the demonstration and step).

    """
    if subsample < 1:
        raise ValueError(f"subsample must be >= 1, got {subsample}.")
    if isinstance(task.action_space, gym.spaces.Box):
        return _box_transitions(demos, task, subsample, rng)
    n_actions = int(task.action_space.n)
    observations, actions = [], []
    for index, traj in enumerate(demos):
        acts = np.asarray(traj.acts).reshape(len(traj.acts), -1)
        if acts.shape[1] != 1:
            raise ValueError(
                f"demonstration {index}: acts has shape {np.shape(traj.acts)}; "
                "expected one discrete action per step."
            )
        acts = acts[:, 0]
        bad = np.flatnonzero((acts < 0) | (acts >= n_actions) | (acts != np.round(acts)))
        if bad.size:
            raise ValueError(
                f"demonstration {index}: acts[{bad[0]}] = {acts[bad[0]]} is not an action "
                f"of {task.action_space} (task '{task.env}')."
            )
        _append_subsampled(observations, actions, traj, acts.astype(np.int64), subsample, rng)
    return np.concatenate(observations), np.concatenate(actions)


def _box_transitions(
    demos: Sequence[Trajectory], task: Task, subsample: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`demo_transitions` for a flat ``Box`` action space."""
    space = task.action_space
    observations, actions = [], []
    for index, traj in enumerate(demos):
        acts = np.asarray(traj.acts, dtype=np.float64).reshape(len(traj.acts), -1)
        if acts.shape[1] != space.shape[0]:
            raise ValueError(
                f"demonstration {index}: acts has shape {np.shape(traj.acts)}; "
                f"expected {space.shape[0]} action dimensions per step."
            )
        outside = ~np.isfinite(acts) | (acts < space.low) | (acts > space.high)
        bad = np.flatnonzero(outside.any(axis=1))
        if bad.size:
            raise ValueError(
                f"demonstration {index}: acts[{bad[0]}] = {acts[bad[0]].tolist()} is not an "
                f"action of {space} (task '{task.env}')."
            )
        _append_subsampled(observations, actions, traj, acts.astype(np.float32), subsample, rng)
    return np.concatenate(observations), np.concatenate(actions)


def _append_subsampled(
    observations: list[np.ndarray],
    actions: list[np.ndarray],
    traj: Trajectory,
    acts: np.ndarray,
    subsample: int,
    rng: np.random.Generator,
) -> None:
    """Append every ``subsample``-th pair of ``traj`` (random offset) to the two lists."""
    offset = int(rng.integers(subsample)) if subsample > 1 else 0
    observations.append(np.asarray(traj.obs)[:-1][offset::subsample])
    actions.append(acts[offset::subsample])
