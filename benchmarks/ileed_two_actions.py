"""ILEED on a two-action task: does its greedy policy agree with the demonstrations?

With two actions ILEED's likelihood of a demonstrated action,
``sigma pi(a|s) + (1 - sigma)(1 - pi(a|s))``, is unchanged when ``sigma`` and
``pi`` are both flipped at a state, so clean data cannot tell the policy from
its inverse. This fits ILEED to clean demonstrations of a two-action task and
reports, per seed, how often its greedy action equals the demonstrated one on
the demonstrations' own states (BC's beside it) and ILEED's mean expertise.

Usage:
    python benchmarks/ileed_two_actions.py --env seals-cartpole --seeds 0 100 101
"""

from __future__ import annotations

import argparse

import numpy as np
from imitation.data.rollout import flatten_trajectories

from harness import plugins
from harness.demos import generate


def agreement(policy, obs: np.ndarray, acts: np.ndarray) -> float:
    """Fraction of states where the greedy action is the demonstrated one."""
    greedy, _ = policy.predict(obs, deterministic=True)
    return float(np.mean(greedy == acts))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="seals-cartpole")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 100, 101])
    args = parser.parse_args(argv)
    spec = plugins.get_env(args.env)
    print(f"{args.env}, 10 clean demonstrations")
    print("seed  ILEED agrees  BC agrees  ILEED mean expertise (min-max)")
    for seed in args.seeds:
        clean = generate(spec, 10, seed=seed)
        demos = list(clean.trajectories)
        pairs = flatten_trajectories(demos)
        obs, acts = pairs.obs, pairs.acts
        ileed = plugins.make_learner("ileed").fit(demos, spec.task(), seed=seed)
        bc = plugins.make_learner("bc").fit(demos, spec.task(), seed=seed)
        w = ileed.weights
        print(
            f"{seed:4d}  {agreement(ileed.policy, obs, acts):12.3f}  "
            f"{agreement(bc.policy, obs, acts):9.3f}  {w.min():.2f}-{w.max():.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
