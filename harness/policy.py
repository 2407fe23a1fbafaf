"""The policy contract: one ``predict`` for every policy the harness runs.

Learned policies, experts, the wrong policies corruptions roll out and the
reference policies all follow stable-baselines3's ``predict`` convention, so
SB3's ``evaluate_policy`` and the harness's rollouts run any of them. Like
SB3's ``BasePolicy``, :class:`Policy` implements :meth:`Policy.predict` once
(batching, greedy versus sampled actions, the recurrent-state pass-through);
a subclass says only what its actions are:

* a policy over discrete actions implements :meth:`Policy.action_probabilities`;
  the base then plays the most probable action when greedy and samples from its
  own seeded generator otherwise (:func:`sample_actions`);
* a policy over a bounded ``Box`` of continuous actions subclasses
  :class:`BoxPolicy` and implements :meth:`BoxPolicy.mean_action` and
  :meth:`BoxPolicy.draw_action`; the base plays the mean when greedy and a
  draw otherwise, both clipped to the box;
* a policy whose greedy or sampled actions are computed another way (a
  tie-break of its own, a wrapped policy) overrides :meth:`Policy.greedy` or
  :meth:`Policy.sample`, or both.

Anything with a ``predict`` of this signature works where a policy is
expected; subclassing :class:`Policy` is how not to write ``predict`` again.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def sample_actions(probabilities: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Draw one action per row of ``probabilities`` by inverse-CDF sampling.

    One uniform draw per row, so a policy's sampled actions are reproducible
    from its generator's seed whatever the batch holds.

    Args:
        probabilities: ``pi(a | s)`` per row, shape ``(N, |A|)``; rows sum to 1.
        rng: The policy's generator.

    Returns:
        The actions, shape ``(N,)``.

    """
    draws = rng.random((len(probabilities), 1))
    actions = (probabilities.cumsum(axis=1) < draws).sum(axis=1)
    # Rounding can leave a row's total just below a draw near 1.
    return np.minimum(actions, probabilities.shape[1] - 1)


class Policy:
    """A policy in the stable-baselines3 ``predict`` convention, ``predict`` written once.

    Args:
        seed: Seed of the generator :attr:`rng` that sampled actions come from;
            ``None`` for a policy that draws no random numbers of its own.
        observation_shape: Shape of one observation. When given, ``predict``
            also accepts a single observation (and returns a single action);
            otherwise every observation it gets is a batch ``(N, *obs_shape)``.

    """

    def __init__(
        self, *, seed: int | None = None, observation_shape: Sequence[int] | None = None
    ) -> None:
        self.rng = None if seed is None else np.random.default_rng(seed)
        self.observation_shape = None if observation_shape is None else tuple(observation_shape)

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Return actions for a batch of observations ``(n_envs, *obs_shape)``.

        Args:
            observation: A batch of observations, or one observation when the
                policy knows its observation shape.
            state: Recurrent state; returned unchanged (these policies are feed-forward).
            episode_start: Which batch entries start a new episode; unused.
            deterministic: Greedy actions when true, sampled actions otherwise.

        Returns:
            The actions, shape ``(n_envs, *action_shape)`` (one action for a
            single observation), and ``state``.

        """
        obs = np.asarray(observation)
        single = self.observation_shape is not None and obs.shape == self.observation_shape
        # A Discrete environment's batch of one can arrive as a bare scalar.
        batch = obs[None] if single else np.atleast_1d(obs)
        actions = self.greedy(batch) if deterministic else self.sample(batch)
        return (actions[0] if single else actions), state

    def action_probabilities(self, observations: np.ndarray) -> np.ndarray:
        """Return ``pi(a | s)`` for a batch of observations, shape ``(N, |A|)``.

        Discrete policies implement it; the default :meth:`greedy` and
        :meth:`sample` are built on it.
        """
        raise NotImplementedError(
            f"{type(self).__name__} gives no action probabilities; it must override "
            "greedy() and sample()."
        )

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        """Return the greedy actions of a batch: the most probable (lowest index on ties)."""
        return self.action_probabilities(observations).argmax(axis=1)

    def sample(self, observations: np.ndarray) -> np.ndarray:
        """Return actions of a batch sampled from :meth:`action_probabilities` with :attr:`rng`."""
        if self.rng is None:
            raise RuntimeError(f"{type(self).__name__} was built without a seed; it cannot sample.")
        return sample_actions(self.action_probabilities(observations), self.rng)


class BoxPolicy(Policy):
    """A policy over a bounded ``Box`` of continuous actions, its actions clipped to the box.

    Subclasses give the greedy action (:meth:`mean_action`) and a sampled one
    (:meth:`draw_action`); :meth:`greedy` and :meth:`sample` clip them to
    ``[low, high]`` and cast them to the bounds' dtype, so an environment never
    sees an action outside its space.

    Args:
        low: Lower bounds of the action box, shape ``action_shape``.
        high: Upper bounds, shape ``action_shape``.
        seed: Seed of :attr:`rng`; ``None`` for a policy that draws no random numbers.
        observation_shape: As for :class:`Policy`.

    Raises:
        ValueError: The bounds differ in shape, are not finite or are not ``low <= high``.

    """

    def __init__(
        self,
        low: np.ndarray,
        high: np.ndarray,
        *,
        seed: int | None = None,
        observation_shape: Sequence[int] | None = None,
    ) -> None:
        super().__init__(seed=seed, observation_shape=observation_shape)
        self.low, self.high = np.asarray(low), np.asarray(high)
        if (
            self.low.shape != self.high.shape
            or not np.all(np.isfinite(self.low) & np.isfinite(self.high))
            or np.any(self.low > self.high)
        ):
            raise ValueError(
                f"A Box policy needs finite bounds of one shape with low <= high; got "
                f"low={self.low.tolist()}, high={self.high.tolist()}."
            )

    def mean_action(self, observations: np.ndarray) -> np.ndarray:
        """Return the greedy actions of a batch, shape ``(N, *action_shape)``, before clipping."""
        raise NotImplementedError(f"{type(self).__name__} must implement mean_action().")

    def draw_action(self, observations: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return sampled actions of a batch drawn with ``rng``, before clipping."""
        raise NotImplementedError(f"{type(self).__name__} must implement draw_action().")

    def clip(self, actions: np.ndarray) -> np.ndarray:
        """Return ``actions`` clipped to the box, in the bounds' dtype."""
        return np.clip(actions, self.low, self.high).astype(self.low.dtype)

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        """Return the clipped :meth:`mean_action`."""
        return self.clip(self.mean_action(observations))

    def sample(self, observations: np.ndarray) -> np.ndarray:
        """Return the clipped :meth:`draw_action`, drawn with :attr:`rng`."""
        if self.rng is None:
            raise RuntimeError(f"{type(self).__name__} was built without a seed; it cannot sample.")
        return self.clip(self.draw_action(observations, self.rng))
