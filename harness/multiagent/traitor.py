"""``traitor``: joint demonstrations in which one agent betrays the team.

In each corrupted joint demonstration one agent (drawn uniformly, or fixed
by the ``agent`` option) follows an adversarial policy while its teammates
stay expert. The demonstrations are real episodes of the environment, so the
teammates' observations show the traitor's effect, but their actions are
the expert's: the ground truth marks only the traitor's trajectory, exactly
one per corrupted joint demonstration. A robust learner must therefore find
one bad trajectory inside an otherwise good team episode.

The adversarial policy is the environment's own (``MultiAgentEnvSpec.adversary``;
in ``simple-spread`` the agent steers into its nearest teammate, leaving a
landmark uncovered and colliding), or uniformly random actions. Every agent
samples its actions like :meth:`MultiAgentEnvSpec.generate` does.

Like every corruption of a multi-agent dataset it runs on the team's
centralized view (:mod:`harness.multiagent.joint_corruption`), so the add
and replace mechanics are the shared ones of :class:`harness.corruption.Corruption`;
it names the traitor in each joint trajectory's ``infos``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, Literal

import numpy as np

from harness.corruption import Corrupted, Corruption
from harness.corruptions.policies import UniformPolicy
from harness.envs.spec import EnvSpec
from harness.options import OptionError
from harness.seeding import derive_seed

if TYPE_CHECKING:
    from imitation.data.types import TrajectoryWithRew


@dataclass(frozen=True)
class TraitorOptions:
    """Options of traitor.

    Attributes:
        policy: What the traitor plays: the environment's ``"adversary"``, or
            uniformly ``"random"`` actions.
        agent: Index of the agent that betrays; ``None`` draws one uniformly
            per corrupted demonstration.

    """

    policy: Literal["adversary", "random"] = "adversary"
    agent: int | None = None

    def __post_init__(self) -> None:
        if self.agent is not None and self.agent < 0:
            raise OptionError(
                f"traitor option 'agent' must be a non-negative index, got {self.agent}."
            )


class Traitor(Corruption):
    """Joint demonstrations in which one agent plays an adversarial policy; it alone is labeled."""

    Options: ClassVar[type] = TraitorOptions
    name: ClassVar[str] = "traitor"
    relabels: ClassVar[bool] = False

    def _corrupt(
        self, spec: EnvSpec, originals: Sequence[TrajectoryWithRew], count: int, *, seed: int
    ) -> Corrupted:
        from harness.demos import episode_seeds
        from harness.multiagent.centralized import JointEnvSpec, joint_trajectory
        from harness.multiagent.rollout import rollout_joint

        if not isinstance(spec, JointEnvSpec):
            raise ValueError(
                f"Corruption 'traitor' needs a multi-agent environment (kind 'pettingzoo'); "
                f"'{spec.name}' is of kind '{spec.kind}'."
            )
        team = spec.team
        n = team.n_agents
        if self.options.agent is not None and self.options.agent >= n:
            raise OptionError(
                f"traitor option 'agent' is {self.options.agent}, but '{team.name}' has "
                f"agents 0..{n - 1}."
            )
        n_actions = int(team.spaces[1].n)
        if self.options.policy == "adversary":
            adversary = team.load_adversary(derive_seed(seed, "adversary"))
        else:
            adversary = UniformPolicy(n_actions, derive_seed(seed, "adversary"))
        expert = team.load_expert(derive_seed(seed, "expert"))
        if self.options.agent is None:
            traitors = np.random.default_rng(derive_seed(seed, "agents")).integers(n, size=count)
        else:
            traitors = np.full(count, self.options.agent)
        teams = [[adversary if k == t else expert for k in range(n)] for t in traitors]
        seeds = episode_seeds(derive_seed(seed, "episodes"), count)
        episodes = rollout_joint(team, teams, seeds, deterministic=False)
        trajectories = tuple(
            joint_trajectory(e, n_actions, corrupted_agents=[int(t)])
            for e, t in zip(episodes, traitors, strict=True)
        )
        return Corrupted(trajectories, tuple(seeds))
