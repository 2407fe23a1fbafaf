"""PettingZoo MPE ``simple_spread_v3`` as the ``simple-spread`` benchmark.

Three agents and three landmarks start at uniformly random places in
``[-1, 1]²``. Every step each agent is rewarded ``0.5 * global + 0.5 * local``:
the global part is minus the sum, over landmarks, of the distance to the
closest agent; the local part is minus one per teammate it overlaps. An
episode lasts 25 steps; the team return sums all agents' rewards. The
expert and the adversary are in :mod:`harness.multiagent.spread_expert`, the
linear learners' features in :mod:`harness.multiagent.spread_features`.
"""

from __future__ import annotations

from harness.multiagent.spec import MultiAgentEnvSpec
from harness.multiagent.spread_features import SpreadFeatures

N_AGENTS = 3
HORIZON = 25

SIMPLE_SPREAD = MultiAgentEnvSpec(
    name="simple-spread",
    gym_id="simple_spread_v3",
    horizon=HORIZON,
    description=(
        "PettingZoo MPE simple_spread_v3: 3 agents cover 3 landmarks; one shared policy, "
        "team return."
    ),
    expert="harness.multiagent.spread_expert:load_expert",
    features=SpreadFeatures(N_AGENTS),
    episode_end="horizon",
    make_kwargs={
        "N": N_AGENTS,
        "local_ratio": 0.5,
        "max_cycles": HORIZON,
        "continuous_actions": False,
    },
    reference_package="harness.multiagent",
    parallel_env="pettingzoo.mpe.simple_spread_v3:parallel_env",
    adversary="harness.multiagent.spread_expert:load_adversary",
)
