"""One agent of a team as a single-agent Gymnasium environment, for learners that interact.

Interactive learners (FEM, GTAL) need a ``gymnasium.Env``. With parameter
sharing any agent is "the" agent, so the view draws one agent uniformly at
every reset and hands it to the learner; the teammates follow a fixed
partner policy (the greedy expert, see :meth:`MultiAgentEnvSpec.make_env`).
The learner thus learns a best response inside an expert team; evaluation
afterwards runs the learned policy for every agent. Observations are the
controlled agent's observation plus its one-hot identity, rewards its own
reward, and the episode ends when the team's does.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

if TYPE_CHECKING:
    from harness.multiagent.spec import MultiAgentEnvSpec
    from harness.policy import Policy


class AgentView(gym.Env):
    """A uniformly drawn agent of ``spec``'s team, its teammates following ``partner``.

    Args:
        spec: The multi-agent environment.
        partner: The teammates' policy (SB3 convention, learner observations); played greedily.
        render_mode: Passed to the parallel environment.

    """

    def __init__(
        self, spec: MultiAgentEnvSpec, partner: Policy, render_mode: str | None = None
    ) -> None:
        self.observation_space, self.action_space = spec.spaces
        self.render_mode = render_mode
        self._agents = spec.agents
        self._identities = np.eye(len(self._agents), dtype=self.observation_space.dtype)
        self._partner = partner
        self._env = spec.make_parallel_env(render_mode=render_mode)
        self._agent = 0
        self._observations = np.zeros((len(self._agents), spec.agent_spaces[0].shape[0]))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start a team episode and draw the agent the learner controls (``info["agent"]``)."""
        super().reset(seed=seed)
        observations, _ = self._env.reset(seed=seed, options=options)
        self._observations = self._stack(observations)
        self._agent = int(self.np_random.integers(len(self._agents)))
        return self._observe(), {"agent": self._agent}

    def step(self, action):
        """Act for the controlled agent while the teammates follow the partner policy."""
        others = [k for k in range(len(self._agents)) if k != self._agent]
        batch = np.concatenate([self._observations[others], self._identities[others]], axis=1)
        partner_actions, _ = self._partner.predict(batch, deterministic=True)
        actions = {
            self._agents[k]: int(a) for k, a in zip(others, np.ravel(partner_actions), strict=True)
        }
        actions[self._agents[self._agent]] = int(np.asarray(action).item())
        observations, rewards, terminations, truncations, _ = self._env.step(actions)
        self._observations = self._stack(observations)
        me = self._agents[self._agent]
        return (
            self._observe(),
            float(rewards[me]),
            bool(terminations[me]),
            bool(truncations[me]),
            {"agent": self._agent},
        )

    def render(self):
        """Render the whole team (the parallel environment's rendering)."""
        return self._env.render()

    def close(self) -> None:
        """Close the parallel environment."""
        self._env.close()

    def _stack(self, observations: dict) -> np.ndarray:
        return np.stack([np.asarray(observations[a]) for a in self._agents])

    def _observe(self) -> np.ndarray:
        return np.concatenate([self._observations[self._agent], self._identities[self._agent]])
