"""The harness's evaluation loop against stable-baselines3's ``evaluate_policy``, side by side.

Every job of a sweep ends with 50 greedy evaluation episodes, a third or more
of the job's time for the learners that fit in seconds (the ``evaluate``
timing of the ``robust`` store's rows). For each environment, two policies
are evaluated both ways, one right after the other so that both see the same
machine load: RM-ENT fitted to 10 expert demonstrations (seed 0) and the
environment's expert. The table gives the CPU seconds of each way, their
ratio (SB3's over the harness's; the median of ``--repeats`` runs, whose
order alternates) and whether the two gave the same returns and lengths bit
for bit (they must: stored rows were evaluated the SB3 way).

Usage:
    python benchmarks/evaluation_loop.py
    python benchmarks/evaluation_loop.py --envs seals-cartpole --episodes 10 --repeats 1
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from harness import plugins
from harness.demos import generate
from harness.evaluation import evaluate

ENVS = ["seals-cartpole", "seals-mountaincar", "lunarlander", "gridworld", "pendulum", "hopper"]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=ENVS)
    parser.add_argument("--episodes", type=int, default=50, help="a sweep job's default")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=None, help="also write the table here")
    return parser.parse_args(argv)


def sb3_evaluation(policy, spec, episodes: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Returns and lengths the way the harness evaluated before its own loop."""
    venv = DummyVecEnv([lambda: Monitor(spec.make_env())])
    venv.seed(seed)
    try:
        returns, lengths = evaluate_policy(
            policy, venv, n_eval_episodes=episodes, return_episode_rewards=True, warn=False
        )
    finally:
        venv.close()
    return np.asarray(returns, dtype=np.float64), np.asarray(lengths, dtype=np.int64)


def harness_evaluation(policy, spec, episodes: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    result = evaluate(policy, spec, episodes=episodes, seed=seed)
    return result.returns, result.lengths


def cpu_seconds(run, *args) -> tuple[float, tuple[np.ndarray, np.ndarray]]:
    start = time.process_time()
    out = run(*args)
    return time.process_time() - start, out


def measure(policy, spec, episodes: int, repeats: int) -> tuple[float, float, float, bool]:
    """Median CPU seconds of both ways, the median ratio, and whether they agree exactly."""
    theirs, ours, ratios, same = [], [], [], True
    for repeat in range(repeats):
        order = [sb3_evaluation, harness_evaluation]
        if repeat % 2:
            order.reverse()
        times = {}
        results = {}
        for run in order:
            times[run], results[run] = cpu_seconds(run, policy, spec, episodes, 1)
        a, b = results[sb3_evaluation], results[harness_evaluation]
        same &= np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
        theirs.append(times[sb3_evaluation])
        ours.append(times[harness_evaluation])
        ratios.append(times[sb3_evaluation] / times[harness_evaluation])
    return statistics.median(theirs), statistics.median(ours), statistics.median(ratios), same


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    lines = [
        f"{args.episodes} greedy episodes per evaluation, median of {args.repeats} runs",
        "",
        "| env | policy | SB3 evaluate_policy (s) | harness loop (s) | ratio | same returns |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    print("\n".join(lines), flush=True)
    for name in args.envs:
        spec = plugins.get_env(name)
        demos = generate(spec, 10, seed=0)
        fitted = plugins.make_learner("rment").fit(demos.trajectories, spec.task(0), seed=0)
        for label, policy in (("rment", fitted.policy), ("expert", spec.load_expert(0))):
            theirs, ours, ratio, same = measure(policy, spec, args.episodes, args.repeats)
            line = f"| {name} | {label} | {theirs:.2f} | {ours:.2f} | {ratio:.2f} | {same} |"
            lines.append(line)
            print(line, flush=True)
    if args.out is not None:
        args.out.write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
