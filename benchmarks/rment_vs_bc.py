"""Fit time and return of RM-ENT against BC on the same clean demonstrations (issue #4).

For each environment and seed, both registered learners, ``rment`` (defaults:
``M = "auto"``) and ``bc`` (imitation's BC, the baselines' settings), are fit
to the same ``harness.demos.generate(spec, 10, seed=seed)`` demonstrations,
one right after the other so that both see the same machine load, and
evaluated greedily for ``--episodes`` episodes. Both fit single-threaded
(``Learner.fit`` sets torch to one thread; RM-ENT runs BLAS on one).

Goal: RM-ENT at least 10x faster than BC at equal or better normalized return,
where "equal" means within ``--tolerance`` (default 0.02) of BC's mean.

Usage:
    python benchmarks/rment_vs_bc.py            # 3 seeds, 50 episodes
    python benchmarks/rment_vs_bc.py --quick    # 1 seed, 10 episodes
    python benchmarks/rment_vs_bc.py --envs acrobot --seeds 0 1 2 3 4
"""

from __future__ import annotations

import argparse
import statistics

from harness import plugins
from harness.demos import generate
from harness.evaluation import evaluate

LEARNERS = ("rment", "bc")
SPEEDUP_GOAL = 10.0


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["mountaincar", "acrobot"])
    parser.add_argument("--seeds", nargs="+", type=int, default=None, help="default 0 1 2")
    parser.add_argument("--demos", type=int, default=10, help="clean demonstrations")
    parser.add_argument("--episodes", type=int, default=None, help="evaluation episodes (50)")
    parser.add_argument("--tolerance", type=float, default=0.02, help="'equal' return margin")
    parser.add_argument("--quick", action="store_true", help="1 seed, 10 episodes")
    args = parser.parse_args(argv)
    args.seeds = args.seeds if args.seeds is not None else ([0] if args.quick else [0, 1, 2])
    args.episodes = args.episodes or (10 if args.quick else 50)
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    rows = []
    for env in args.envs:
        spec = plugins.get_env(env)
        for seed in args.seeds:
            demos = list(generate(spec, args.demos, seed=seed).trajectories)
            for name in LEARNERS:
                result = plugins.make_learner(name).fit(demos, spec.task(), seed=seed)
                evaluation = evaluate(result.policy, spec, episodes=args.episodes, seed=seed)
                rows.append((env, seed, name, result.fit_seconds, evaluation.normalized))
                print(
                    f"{env} seed {seed} {name}: {result.fit_seconds:.2f} s, "
                    f"normalized {evaluation.normalized:.3f}",
                    flush=True,
                )

    command = "python benchmarks/rment_vs_bc.py " + " ".join(argv or [])
    print(f"\nRM-ENT vs BC on {args.demos} clean demonstrations; command: {command.strip()}")
    print(
        f"normalized = (R - R_random) / (R_expert - R_random), greedy, {args.episodes} "
        f"episodes; seeds {args.seeds}; medians of fit time, means of return"
    )
    width = max(12, *(len(env) for env in args.envs))
    header = (
        f"{'env':{width}} {'rment s':>8} {'bc s':>8} {'speedup':>8} {'rment norm':>10} "
        f"{'bc norm':>8} {'diff':>7}  verdict"
    )
    print(header)
    print("-" * len(header))
    for env in args.envs:

        def pick(name: str, column: int, env: str = env) -> list[float]:
            return [r[column] for r in rows if r[0] == env and r[2] == name]

        t_rment, t_bc = statistics.median(pick("rment", 3)), statistics.median(pick("bc", 3))
        n_rment, n_bc = statistics.mean(pick("rment", 4)), statistics.mean(pick("bc", 4))
        speedup = t_bc / t_rment
        ok = speedup >= SPEEDUP_GOAL and n_rment >= n_bc - args.tolerance
        print(
            f"{env:{width}} {t_rment:8.2f} {t_bc:8.2f} {speedup:7.1f}x {n_rment:10.3f} "
            f"{n_bc:8.3f} {n_rment - n_bc:+7.3f}  {'pass' if ok else 'FAIL'}"
        )
    return 0


if __name__ == "__main__":
    import sys

    raise SystemExit(main(sys.argv[1:]))
