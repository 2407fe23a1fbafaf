"""How RM-ENT's fit time grows with the number of transitions, 1e4 to 1e6 (issue #4).

Expert trajectories are sampled once (imitation's ``generate_trajectories`` on
``--envs-parallel`` vectorized copies of the environment, the expert
``spec.load_expert(seed)`` sampling its actions) until the largest size is
reached, and kept in ``--cache``. Each size then fits the registered learner
``rment`` with its defaults (``M = "auto"``) to the first whole trajectories
that hold at least that many transitions.

The goal is linear growth. The table prints the fit time, the time per
1e4 transitions, the ratios between consecutive sizes (time ratio against
size ratio) and the L-BFGS iterations; the summary line gives the least-squares
slope of log(time) on log(size) (1.0 is linear) and the same slope for the
time per L-BFGS iteration, which separates the cost of one pass over the data
from the number of passes.

Usage:
    python benchmarks/rment_scaling.py            # 1e4, 3e4, 1e5, 3e5, 1e6 on mountaincar
    python benchmarks/rment_scaling.py --quick    # 1e4, 3e4, 1e5
    python benchmarks/rment_scaling.py --env acrobot --sizes 10000 100000
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from harness import plugins
from harness.dataset import Demonstrations


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="mountaincar")
    parser.add_argument("--sizes", nargs="+", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--envs-parallel", type=int, default=32, help="vectorized envs")
    parser.add_argument("--cache", type=Path, default=Path("/tmp/rment/scaling"))
    parser.add_argument("--quick", action="store_true", help="sizes 1e4, 3e4, 1e5")
    args = parser.parse_args(argv)
    full = [10_000, 30_000, 100_000, 300_000, 1_000_000]
    args.sizes = sorted(args.sizes or (full[:3] if args.quick else full))
    return args


def expert_trajectories(env: str, transitions: int, seed: int, n_envs: int, cache: Path):
    """Return at least ``transitions`` expert transitions as trajectories, cached on disk."""
    from harness import demos as demos_io

    path = cache / f"{env}-{seed}-{transitions}"
    if path.exists():
        return list(demos_io.load(path).trajectories)
    from imitation.data import rollout
    from imitation.data.wrappers import RolloutInfoWrapper
    from stable_baselines3.common.vec_env import DummyVecEnv

    spec = plugins.get_env(env)
    expert = spec.load_expert(seed)
    venv = DummyVecEnv([lambda: RolloutInfoWrapper(spec.make_env()) for _ in range(n_envs)])
    venv.seed(seed)

    def act(observations, states, episode_starts):
        return expert.predict(observations, states, episode_starts, deterministic=False)

    trajectories = rollout.generate_trajectories(
        act,
        venv,
        rollout.make_sample_until(min_timesteps=transitions),
        np.random.default_rng(seed),
    )
    venv.close()
    # The demonstration files hold plain trajectories; drop the wrapper's infos.
    trajectories = [
        type(t)(obs=t.obs, acts=t.acts, infos=None, terminal=t.terminal, rews=t.rews)
        for t in trajectories
    ]
    demos_io.save(Demonstrations.clean(trajectories, env, seed), path, overwrite=True)
    return trajectories


def prefix(trajectories, size: int):
    """The first whole trajectories holding at least ``size`` transitions."""
    ends = np.cumsum([len(t.acts) for t in trajectories])
    return trajectories[: int(np.searchsorted(ends, size)) + 1]


def slope(x: list[float], y: list[float]) -> float:
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    spec = plugins.get_env(args.env)
    pool = expert_trajectories(args.env, args.sizes[-1], args.seed, args.envs_parallel, args.cache)
    rows = []
    for size in args.sizes:
        demos = prefix(pool, size)
        n = sum(len(t.acts) for t in demos)
        result = plugins.make_learner("rment").fit(demos, spec.task(), seed=args.seed)
        d = result.diagnostics
        # L-BFGS iterations of the weight search and of the final policy fit.
        iterations = d["iterations"] + d["policy_iterations"]
        rows.append((n, len(demos), result.fit_seconds, iterations, d["M"], d["inner_fits"]))
        print(
            f"{n} transitions, {len(demos)} demos: {result.fit_seconds:.2f} s, "
            f"{iterations} L-BFGS iterations, M {d['M']:.0f}",
            flush=True,
        )

    command = "python benchmarks/rment_scaling.py " + " ".join(argv or [])
    print(f"\nRM-ENT fit time against transitions on {args.env}; command: {command.strip()}")
    header = (
        f"{'transitions':>11} {'demos':>6} {'fit s':>8} {'s/1e4':>7} {'size x':>7} "
        f"{'time x':>7} {'iters':>6} {'ms/iter':>8} {'M':>6}"
    )
    print(header)
    print("-" * len(header))
    previous = None
    for n, demos, seconds, iterations, m, _ in rows:
        ratios = (
            ("", "")
            if previous is None
            else (f"{n / previous[0]:.2f}", f"{seconds / previous[2]:.2f}")
        )
        print(
            f"{n:11d} {demos:6d} {seconds:8.2f} {seconds / n * 1e4:7.3f} {ratios[0]:>7} "
            f"{ratios[1]:>7} {iterations:6d} {seconds / iterations * 1e3:8.2f} {m:6.0f}"
        )
        previous = (n, demos, seconds)
    sizes = [r[0] for r in rows]
    if len(rows) > 1:
        print(
            f"log-log slope of fit time: {slope(sizes, [r[2] for r in rows]):.2f}; "
            f"of time per L-BFGS iteration: "
            f"{slope(sizes, [r[2] / r[3] for r in rows]):.2f} (1.0 = linear)"
        )
    return 0


if __name__ == "__main__":
    import sys

    raise SystemExit(main(sys.argv[1:]))
