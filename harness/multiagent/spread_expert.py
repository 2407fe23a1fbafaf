"""The scripted expert of simple-spread, and the adversary the ``traitor`` plays.

Each agent observes ``[own velocity (2), own position (2), landmarks
relative to it (2N), teammates relative to it (2(N-1)), teammates'
messages (2(N-1), always zero here)]`` (then, as a learner observation, its
one-hot identity); actions are ``0`` stay, ``1`` left, ``2`` right, ``3``
down, ``4`` up.

The expert is decentralized: every agent solves the same assignment of agents
to landmarks (``scipy.optimize.linear_sum_assignment`` on the distances it
observes) and steers toward its own landmark. Steering scores each action by
where the agent would coast to a stop after taking it, from MPE's dynamics
(``dt``, ``damping`` and the action force below), so it brakes instead of
overshooting. The adversary steers into the nearest teammate instead, which
both leaves a landmark uncovered and makes collisions.
"""

from __future__ import annotations

import abc
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from harness.policy import Policy

#: MPE's world step, velocity damping and action force (``sensitivity``) for unit mass.
DT, DAMPING, FORCE = 0.1, 0.25, 5.0
#: The velocity change of each discrete action: stay, left, right, down, up.
DIRECTIONS = np.array([(0, 0), (-1, 0), (1, 0), (0, -1), (0, 1)], dtype=np.float64)
#: Softmax temperature of the sampling expert, in distance units. At 0.02 about
#: one action in seven differs from the greedy one, at no measurable cost in return.
TEMPERATURE = 0.02


def split_observation(
    observations: np.ndarray, n_agents: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return velocities ``(B, 2)``, landmarks ``(B, N, 2)`` and teammates ``(B, N-1, 2)``.

    Positions are relative to the observing agent. Trailing entries (messages,
    the identity block) are ignored.
    """
    obs = np.asarray(observations, dtype=np.float64)
    landmarks_end = 4 + 2 * n_agents
    teammates_end = landmarks_end + 2 * (n_agents - 1)
    if obs.ndim != 2 or obs.shape[1] < teammates_end:
        raise ValueError(
            f"simple-spread observations of {n_agents} agents need at least {teammates_end} "
            f"columns, got shape {obs.shape}."
        )
    velocity = obs[:, 0:2]
    landmarks = obs[:, 4:landmarks_end].reshape(-1, n_agents, 2)
    teammates = obs[:, landmarks_end:teammates_end].reshape(-1, n_agents - 1, 2)
    return velocity, landmarks, teammates


def steering_scores(velocity: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Score each action by minus the distance from ``target`` to where the agent would stop.

    Args:
        velocity: The agents' velocities, ``(B, 2)``.
        target: The targets relative to the agents, ``(B, 2)``.

    Returns:
        Scores ``(B, 5)``; the best action has the largest.

    """
    # Position moves by the current velocity first; the action changes the
    # velocity, which then decays geometrically: sum_k (1 - damping)^k = 1 / damping.
    next_velocity = (1 - DAMPING) * velocity[:, None, :] + DT * FORCE * DIRECTIONS[None]
    stop = DT * velocity[:, None, :] + DT * next_velocity / DAMPING
    return -np.linalg.norm(target[:, None, :] - stop, axis=-1)


def assigned_landmarks(landmarks: np.ndarray, teammates: np.ndarray) -> np.ndarray:
    """Return, per observing agent, its landmark (relative position) in the team's best assignment.

    Args:
        landmarks: ``(B, N, 2)`` landmark positions relative to the observer.
        teammates: ``(B, N-1, 2)`` teammate positions relative to the observer.

    Returns:
        ``(B, 2)``: the landmark the assignment minimizing the summed
        agent-landmark distance gives the observer (row 0 of the cost matrix).

    """
    targets = np.empty((len(landmarks), 2))
    for b in range(len(landmarks)):
        team = np.vstack([np.zeros((1, 2)), teammates[b]])
        cost = np.linalg.norm(team[:, None, :] - landmarks[b][None, :, :], axis=-1)
        rows, cols = linear_sum_assignment(cost)
        targets[b] = landmarks[b][cols[rows == 0][0]]
    return targets


class _Steering(Policy):
    """Steers each agent toward a target; greedy, or softmax-sampled from a seeded generator."""

    def __init__(self, n_agents: int, seed: int, temperature: float = TEMPERATURE) -> None:
        super().__init__(seed=seed)
        self.n_agents = n_agents
        self.temperature = temperature

    @abc.abstractmethod
    def targets(
        self, velocity: np.ndarray, landmarks: np.ndarray, teammates: np.ndarray
    ) -> np.ndarray:
        """Return each agent's target relative to it, ``(B, 2)``."""

    def _scores(self, observations: np.ndarray) -> np.ndarray:
        velocity, landmarks, teammates = split_observation(observations, self.n_agents)
        return steering_scores(velocity, self.targets(velocity, landmarks, teammates))

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        """Return the best-scoring move toward each agent's target."""
        return self._scores(observations).argmax(axis=1)

    def action_probabilities(self, observations: np.ndarray) -> np.ndarray:
        """Return the softmax of the steering scores at the policy's temperature."""
        scores = self._scores(observations)
        logits = (scores - scores.max(axis=1, keepdims=True)) / self.temperature
        probabilities = np.exp(logits)
        return probabilities / probabilities.sum(axis=1, keepdims=True)


class SpreadExpert(_Steering):
    """Goes to its landmark of the team's minimum-distance assignment.

    Args:
        n_agents: Number of agents (and landmarks).
        seed: Seed of the sampling when not greedy.
        temperature: Softmax temperature of the sampled actions.

    """

    def targets(
        self, velocity: np.ndarray, landmarks: np.ndarray, teammates: np.ndarray
    ) -> np.ndarray:
        """Each agent's assigned landmark."""
        return assigned_landmarks(landmarks, teammates)


class SpreadSaboteur(_Steering):
    """Steers into its nearest teammate: leaves a landmark uncovered and causes collisions.

    Args:
        n_agents: Number of agents (and landmarks).
        seed: Seed of the sampling when not greedy.
        temperature: Softmax temperature of the sampled actions.

    """

    def targets(
        self, velocity: np.ndarray, landmarks: np.ndarray, teammates: np.ndarray
    ) -> np.ndarray:
        """Each agent's nearest teammate."""
        nearest = np.linalg.norm(teammates, axis=-1).argmin(axis=1)
        return teammates[np.arange(len(teammates)), nearest]


def load_expert(spec: Any, seed: int) -> SpreadExpert:
    """Expert factory of the ``simple-spread`` entry."""
    return SpreadExpert(spec.n_agents, seed)


def load_adversary(spec: Any, seed: int) -> SpreadSaboteur:
    """Adversary factory of the ``simple-spread`` entry (what ``traitor`` plays)."""
    return SpreadSaboteur(spec.n_agents, seed)
