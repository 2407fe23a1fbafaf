"""What FEM's and GTAL's inner loop reaches on the task's own reward, at their budget.

FEM and GTAL train their policy with TRPO on a learned reward. Trained with
the task's true reward instead, the same TRPO (the settings, batch, network
and environment steps :mod:`harness.learners.apprenticeship` uses, and
observations standardized with 10 expert demonstrations' statistics, all
their states) shows what that budget allows: a learned reward that scores far
below it is the reward's failure, not the budget's. This
script trains it so for ``--env-steps`` steps and prints, per task and seed,
the greedy policy's normalized return over ``--episodes`` episodes (evaluated
as sweeps evaluate, :func:`harness.evaluation.evaluate`), beside the
normalized return of the training episodes in the first and the last tenth.

Usage:
    python benchmarks/inner_loop_ceiling.py --envs lunarlander lunarlander-continuous hopper \\
        --seeds 100 101 --out benchmarks/results/inner-loop-ceiling
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from harness import plugins
from harness.demos import generate
from harness.evaluation import evaluate
from harness.learners.apprenticeship import ApprenticeshipOptions
from harness.learners.policies import Standardization


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["lunarlander"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[100, 101])
    parser.add_argument("--env-steps", type=int, default=100_000)
    parser.add_argument("--min-iterations", type=int, default=20)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--out", type=Path, default=Path("/tmp/inner-loop-ceiling"))
    return parser.parse_args(argv)


def train(env: str, seed: int, env_steps: int, min_iterations: int, episodes: int) -> dict:
    """Train the apprenticeship learners' TRPO on ``env``'s true reward; evaluate it."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    torch.set_num_threads(1)
    spec = plugins.get_env(env)
    task = spec.task(env_step_budget=env_steps)
    opts = ApprenticeshipOptions(min_iterations=min_iterations)
    n_steps, iterations = opts.iteration_plan(env_steps)  # FEM's and GTAL's batches
    clean = generate(spec, 10, seed=seed)
    expert_obs = np.concatenate([np.asarray(t.obs, dtype=np.float64) for t in clean.trajectories])
    standardization = Standardization.fit(expert_obs, task.observation_space)
    monitors = [Monitor(task.make_env()) for _ in range(opts.n_envs)]
    venv = DummyVecEnv([lambda m=m: m for m in monitors])
    model = opts.make_policy_step(venv, standardization, n_steps=n_steps, seed=seed)
    model.learn(total_timesteps=iterations * n_steps * opts.n_envs)
    # Training episodes in the order they ended: the environments step in lockstep, so an
    # episode ends at its environment's step count (ties broken by environment index).
    ended = sorted(
        (step, i, reward)
        for i, m in enumerate(monitors)
        for step, reward in zip(
            np.cumsum(m.get_episode_lengths()), m.get_episode_rewards(), strict=True
        )
    )
    training = [reward for _, _, reward in ended]
    tenth = max(1, len(training) // 10)
    greedy = evaluate(model, spec, episodes=episodes, seed=seed)
    return {
        "env": env,
        "seed": seed,
        "env_steps": env_steps,
        "batch": n_steps * opts.n_envs,
        "training_episodes": len(training),
        "first_tenth": spec.reference.normalize(float(np.mean(training[:tenth]))),
        "last_tenth": spec.reference.normalize(float(np.mean(training[-tenth:]))),
        "greedy_mean_return": greedy.mean,
        "greedy_normalized": greedy.normalized,
    }


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "results.jsonl"
    rows = [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []
    done = {(r["env"], r["seed"], r["env_steps"]) for r in rows}
    for env in args.envs:
        for seed in args.seeds:
            if (env, seed, args.env_steps) in done:
                continue
            row = train(env, seed, args.env_steps, args.min_iterations, args.episodes)
            rows.append(row)
            with path.open("a") as handle:
                handle.write(json.dumps(row) + "\n")
            print(json.dumps(row), flush=True)
    print("env                     seed  steps    batch  training (first -> last tenth)  greedy")
    for r in rows:
        print(
            f"{r['env']:23s} {r['seed']:4d} {r['env_steps']:7d} {r['batch']:6d}  "
            f"{r['first_tenth']:6.2f} -> {r['last_tenth']:6.2f} ({r['training_episodes']} ep.)"
            f"          {r['greedy_normalized']:6.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
