"""Multi-agent environments through PettingZoo's parallel API, with parameter sharing.

A team's demonstrations are joint episodes; learners see them as one
single-agent trajectory per agent, the agent's one-hot identity appended to
its observation, so every registered learner works unchanged
(:mod:`harness.multiagent.sharing`). Evaluation runs the learned policy for
every agent and scores the team return (:mod:`harness.multiagent.evaluation`).
Corruptions apply to whole joint demonstrations
(:mod:`harness.multiagent.joint_corruption`), and :mod:`harness.multiagent.traitor`
corrupts one agent of a demonstration. The spec type is
:class:`~harness.multiagent.spec.MultiAgentEnvSpec`; ``simple-spread`` is the
built-in environment (:mod:`harness.multiagent.simple_spread`).
"""

from harness.multiagent.spec import MultiAgentEnvSpec

__all__ = ["MultiAgentEnvSpec"]
