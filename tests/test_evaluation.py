"""The evaluation loop gives the episodes stable-baselines3's ``evaluate_policy`` gives.

Rows in the committed stores were evaluated with SB3's ``evaluate_policy`` on
a seeded ``DummyVecEnv`` with a ``Monitor``; the harness's own loop must give
the same returns and lengths, bit for bit, for greedy and sampled actions,
discrete and continuous actions, and array and discrete observations. The
oracle here is SB3's pipeline itself.
"""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from harness import plugins
from harness.evaluation import evaluate
from harness.policy import BoxPolicy, Policy


class LinearSoftmax(Policy):
    """A fixed softmax over a random linear map of the observation (its cast included)."""

    def __init__(self, n_obs: int, n_actions: int, seed: int) -> None:
        super().__init__(seed=seed)
        self.map = np.random.default_rng(seed + 1).normal(size=(n_obs, n_actions))
        self.dtypes: list[np.dtype] = []

    def action_probabilities(self, observations: np.ndarray) -> np.ndarray:
        self.dtypes.append(observations.dtype)
        logits = observations.reshape(len(observations), -1).astype(np.float64) @ self.map
        logits -= logits.max(axis=1, keepdims=True)
        return np.exp(logits) / np.exp(logits).sum(axis=1, keepdims=True)


class TabularPolicy(Policy):
    """A fixed random action distribution per cell of a discrete observation space."""

    def __init__(self, n_cells: int, n_actions: int, seed: int) -> None:
        super().__init__(seed=seed)
        table = np.random.default_rng(seed + 1).random((n_cells, n_actions))
        self.table = table / table.sum(axis=1, keepdims=True)

    def action_probabilities(self, observations: np.ndarray) -> np.ndarray:
        return self.table[observations.astype(np.int64)]


class LinearGaussian(BoxPolicy):
    """A fixed linear mean with unit noise on a bounded box."""

    def __init__(self, n_obs: int, low: np.ndarray, high: np.ndarray, seed: int) -> None:
        super().__init__(low, high, seed=seed)
        self.map = np.random.default_rng(seed + 1).normal(size=(n_obs, low.size))

    def mean_action(self, observations: np.ndarray) -> np.ndarray:
        return observations.astype(np.float64) @ self.map

    def draw_action(self, observations: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        mean = self.mean_action(observations)
        return mean + rng.standard_normal(mean.shape)


class StateRecorder(Policy):
    """Returns a counter as its recurrent state and records what it is handed back."""

    def __init__(self, n_actions: int) -> None:
        super().__init__()
        self.n_actions = n_actions
        self.calls: list[tuple[object, bool]] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        self.calls.append((state, bool(episode_start[0])))
        count = len(self.calls)
        return np.array([count % self.n_actions]), (np.array([count]),)


def sb3_returns(policy, spec, *, episodes: int, seed: int, deterministic: bool):
    """The pipeline the committed rows were evaluated with."""
    venv = DummyVecEnv([lambda: Monitor(spec.make_env())])
    venv.seed(seed)
    returns, lengths = evaluate_policy(
        policy,
        venv,
        n_eval_episodes=episodes,
        deterministic=deterministic,
        return_episode_rewards=True,
        warn=False,
    )
    venv.close()
    return np.asarray(returns, dtype=np.float64), np.asarray(lengths)


def make_policy(env: str, seed: int):
    spec = plugins.get_env(env)
    observations, actions = spec.spaces
    if env == "gridworld":
        return spec, TabularPolicy(observations.n, actions.n, seed)
    n_obs = int(np.prod(observations.shape))
    if hasattr(actions, "n"):
        return spec, LinearSoftmax(n_obs, int(actions.n), seed)
    return spec, LinearGaussian(n_obs, actions.low, actions.high, seed)


@pytest.mark.parametrize("deterministic", [True, False])
@pytest.mark.parametrize(
    ("env", "episodes"),
    [("cartpole", 12), ("seals-mountaincar", 3), ("gridworld", 12), ("pendulum", 3)],
)
def test_returns_and_lengths_equal_sb3s(env: str, episodes: int, deterministic: bool) -> None:
    spec, ours = make_policy(env, seed=3)
    _, theirs = make_policy(env, seed=3)

    result = evaluate(ours, spec, episodes=episodes, seed=11, deterministic=deterministic)
    returns, lengths = sb3_returns(
        theirs, spec, episodes=episodes, seed=11, deterministic=deterministic
    )

    np.testing.assert_array_equal(result.returns, returns)
    np.testing.assert_array_equal(result.lengths, lengths)
    assert result.normalized == spec.reference.normalize(float(returns.mean()))
    if not deterministic:
        # Both drew the same numbers from the policy's generator, and no more.
        assert ours.rng.random() == theirs.rng.random()


def test_varied_episode_lengths_are_counted_like_sb3s() -> None:
    # A random linear policy drops CartPole's pole after a different number of steps each time.
    spec, ours = make_policy("cartpole", seed=5)
    _, theirs = make_policy("cartpole", seed=5)

    result = evaluate(ours, spec, episodes=20, seed=0, deterministic=False)
    _, lengths = sb3_returns(theirs, spec, episodes=20, seed=0, deterministic=False)

    assert len(set(result.lengths.tolist())) > 5
    np.testing.assert_array_equal(result.lengths, lengths)


def test_observations_reach_the_policy_in_the_spaces_dtype() -> None:
    spec, policy = make_policy("cartpole", seed=0)

    evaluate(policy, spec, episodes=2, seed=0)

    assert set(policy.dtypes) == {spec.spaces[0].dtype}


def test_recurrent_state_and_episode_starts_are_passed_like_sb3s() -> None:
    spec = plugins.get_env("cartpole")
    ours, theirs = StateRecorder(2), StateRecorder(2)

    evaluate(ours, spec, episodes=4, seed=2)
    sb3_returns(theirs, spec, episodes=4, seed=2, deterministic=True)

    assert [start for _, start in ours.calls] == [start for _, start in theirs.calls]
    assert ours.calls[0][0] is None
    assert [int(state[0][0]) for state, _ in ours.calls[1:]] == list(range(1, len(ours.calls)))
    assert sum(start for _, start in ours.calls) == 4


class Unbatched(Policy):
    """Answers a batch of one with a bare action, against the predict convention."""

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        return np.int64(0), state


def test_a_policy_that_does_not_batch_its_actions_gets_a_clear_error() -> None:
    spec = plugins.get_env("cartpole")

    with pytest.raises(ValueError, match=r"Unbatched.predict returned actions of shape \(\)"):
        evaluate(Unbatched(), spec, episodes=1, seed=0)
