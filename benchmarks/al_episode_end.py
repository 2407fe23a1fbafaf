"""FEM and GTAL where an episode ends both ways: the reward shift against an absorbing state.

LunarLander ends when the lander comes to rest and when it crashes. Ho et
al.'s reward shift (:class:`harness.learners.linear_cost.RunningShift`)
assumes one kind of end: the registered LunarLander tasks declare
``episode_end = "success"`` (their experts land), so every learned reward is
<= 0, and a crash, which ends the episode sooner, pays. Kostrikov et al.
(2019, "Discriminator-Actor-Critic") remove that termination bias with an
absorbing state instead. This script fits FEM and GTAL both ways to the same
10 clean demonstrations:

- ``shift``: the task as registered, what sweeps run;
- ``absorb``: trained in seals' ``AbsorbAfterDoneWrapper`` up to the task's
  horizon (after the end the final observation repeats and the actions are
  ignored, so the learned reward prices where the episode ended), with no
  shift, and every demonstration padded to the horizon with its final
  observation and action, so that the expert's feature expectation covers the
  same steps as the policy's.

Both policies are evaluated greedily on the task itself, as sweeps evaluate
(:func:`harness.evaluation.evaluate`; an absorbed step would add nothing to
the return).

Usage:
    python benchmarks/al_episode_end.py --envs lunarlander lunarlander-continuous \\
        --seeds 100 101 --out benchmarks/results/al-episode-end
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from imitation.data.types import TrajectoryWithRew

from harness import plugins
from harness.demos import generate
from harness.evaluation import evaluate

VARIANTS = ("shift", "absorb")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["lunarlander"])
    parser.add_argument("--learners", nargs="+", default=["fem", "gtal"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[100, 101])
    parser.add_argument("--env-steps", type=int, default=100_000)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--out", type=Path, default=Path("/tmp/al-episode-end"))
    return parser.parse_args(argv)


def padded(trajectory: TrajectoryWithRew, horizon: int) -> TrajectoryWithRew:
    """``trajectory`` continued to ``horizon`` steps in its final state, as the wrapper does."""
    extra = horizon - len(trajectory.acts)
    if extra <= 0:
        return trajectory
    return TrajectoryWithRew(
        obs=np.concatenate([trajectory.obs, np.repeat(trajectory.obs[-1:], extra, axis=0)]),
        acts=np.concatenate([trajectory.acts, np.repeat(trajectory.acts[-1:], extra, axis=0)]),
        infos=None,
        terminal=False,
        rews=np.concatenate([trajectory.rews, np.zeros(extra)]),
    )


def fit(env: str, learner: str, seed: int, variant: str, env_steps: int, episodes: int) -> dict:
    """Fit ``learner`` one way (``variant``) and evaluate it on the task."""
    from seals.util import AbsorbAfterDoneWrapper

    torch.set_num_threads(1)
    spec = plugins.get_env(env)
    demos = list(generate(spec, 10, seed=seed).trajectories)
    task = spec.task(env_step_budget=env_steps)
    if variant == "absorb":

        def make_env() -> gym.Env:
            return gym.wrappers.TimeLimit(AbsorbAfterDoneWrapper(spec.make_env()), spec.horizon)

        task = dataclasses.replace(task, make_env=make_env, episode_end="horizon")
        demos = [padded(t, spec.horizon) for t in demos]
    # min_iterations = 20 as in the robust suite: 20 TRPO steps of 5,000 pairs at 100,000.
    result = plugins.make_learner(learner, {"min_iterations": "20"}).fit(demos, task, seed=seed)
    greedy = evaluate(result.policy, spec, episodes=episodes, seed=seed)
    # Iterations in which no training episode ended have no return (None).
    curve = [r for r in result.diagnostics["curve"]["mean_return"] if r is not None]
    return {
        "env": env,
        "learner": learner,
        "seed": seed,
        "variant": variant,
        "env_steps": env_steps,
        "mean_return": greedy.mean,
        "normalized": greedy.normalized,
        "training_first": spec.reference.normalize(curve[0]),
        "training_last": spec.reference.normalize(curve[-1]),
    }


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "results.jsonl"
    rows = [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []
    done = {(r["env"], r["learner"], r["seed"], r["variant"], r["env_steps"]) for r in rows}
    for env in args.envs:
        for learner in args.learners:
            for seed in args.seeds:
                for variant in VARIANTS:
                    if (env, learner, seed, variant, args.env_steps) in done:
                        continue
                    row = fit(env, learner, seed, variant, args.env_steps, args.episodes)
                    rows.append(row)
                    with path.open("a") as handle:
                        handle.write(json.dumps(row) + "\n")
                    print(json.dumps(row), flush=True)
    print("env                     learner seed  greedy normalized: shift  absorb")
    for key in sorted({(r["env"], r["learner"], r["seed"]) for r in rows}):
        by = {
            r["variant"]: r["normalized"]
            for r in rows
            if (r["env"], r["learner"], r["seed"]) == key
        }
        cells = "  ".join(f"{by[v]:6.2f}" if v in by else "     -" for v in VARIANTS)
        print(f"{key[0]:23s} {key[1]:7s} {key[2]:4d}                    {cells}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
