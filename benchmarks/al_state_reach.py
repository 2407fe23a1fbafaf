"""How far FEM's and GTAL's policies leave the expert's states (issue 14's robust suite).

Ho et al.'s cost is linear in the observation standardized with the expert
data's statistics, ``z``. On a task that ends when the pole falls (CartPole)
a policy cannot stay far from the expert's states for long; on a fixed-horizon
task it can, and a reward linear in ``z`` grows without bound away from them.
This script fits a learner to 10 clean demonstrations, runs its greedy policy
for ``--episodes`` episodes and prints, per observation dimension, the mean
``|z|`` of the states it visits (the expert's own states have mean ``|z|``
below 1 by construction) and its return.

Usage:
    python benchmarks/al_state_reach.py --envs seals-cartpole seals-acrobot \
        --learners fem gtal --seeds 100 101 --out benchmarks/results/al-state-reach
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from harness import plugins
from harness.demos import generate
from harness.learners.policies import Standardization


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["seals-cartpole"])
    parser.add_argument("--learners", nargs="+", default=["fem", "gtal"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[100, 101])
    parser.add_argument("--env-steps", type=int, default=100_000)
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--out", type=Path, default=Path("/tmp/al-state-reach"))
    return parser.parse_args(argv)


def greedy_states(policy, spec, episodes: int, seed: int) -> tuple[np.ndarray, list[float]]:
    """The observations the greedy policy visits, stacked, and its episode returns."""
    env = spec.make_env()
    states, returns = [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        total, done = 0.0, False
        while not done:
            action, _ = policy.predict(obs[None], deterministic=True)
            states.append(obs)
            obs, reward, terminated, truncated, _ = env.step(int(np.asarray(action).reshape(-1)[0]))
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    env.close()
    return np.asarray(states, dtype=np.float64), returns


def reach(env: str, learner: str, seed: int, env_steps: int, episodes: int) -> dict:
    """Fit ``learner`` to 10 clean demonstrations; measure its greedy states in z units."""
    spec = plugins.get_env(env)
    clean = generate(spec, 10, seed=seed)
    expert = np.concatenate([np.asarray(t.obs, dtype=np.float64) for t in clean.trajectories])
    # The statistics Ho et al.'s cost standardizes with (harness.learners.linear_cost).
    scale = Standardization.fit(expert, spec.spaces[0])
    mean, std = scale.mean, scale.std
    options = {"min_iterations": "20"} if learner in ("fem", "gtal") else {}
    result = plugins.make_learner(learner, options).fit(
        list(clean.trajectories), spec.task(env_step_budget=env_steps), seed=seed
    )
    states, returns = greedy_states(result.policy, spec, episodes, seed)
    return {
        "env": env,
        "learner": learner,
        "seed": seed,
        "env_steps": env_steps,
        "mean_return": float(np.mean(returns)),
        "policy_mean_abs_z": (np.abs(states - mean) / std).mean(axis=0).round(2).tolist(),
        "expert_mean_abs_z": (np.abs(expert - mean) / std).mean(axis=0).round(2).tolist(),
    }


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "results.jsonl"
    rows = [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []
    done = {(r["env"], r["learner"], r["seed"]) for r in rows}
    for env in args.envs:
        for learner in args.learners:
            for seed in args.seeds:
                if (env, learner, seed) in done:
                    continue
                row = reach(env, learner, seed, args.env_steps, args.episodes)
                rows.append(row)
                with path.open("a") as handle:
                    handle.write(json.dumps(row) + "\n")
    print("env             learner seed   return  mean |z| per dimension (policy; expert)")
    for r in rows:
        print(
            f"{r['env']:15s} {r['learner']:7s} {r['seed']:4d} {r['mean_return']:8.1f}  "
            f"{r['policy_mean_abs_z']}; {r['expert_mean_abs_z']}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
