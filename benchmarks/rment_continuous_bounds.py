"""RM-ENT on Box actions: the two bounds rules (clip, squash) side by side (issue #15).

Two problems, both with an expert whose actions saturate at the bounds (the
case where the rules differ):

* ``synthetic``: states uniform in [-1, 1]², a 1-D action
  ``a = clip(1.2 s_1 - 0.6 s_2 + 0.1 + 0.1 z, -1, 1)`` (about 30% of the
  steps at a bound), 10 clean demonstrations of 100 steps plus ``k`` whose
  actions are mirrored (``a -> -a``). Reported: how many corrupted
  demonstrations get weight 0, how many clean ones are kept, and the RMSE of
  the greedy action against the expert's greedy action on 2000 fresh states.
* ``pendulum``: Pendulum-v1 (horizon 200) with a scripted expert, the
  saturating PD controller ``u = clip(-10 sin(theta) - 2 theta_dot, -2, 2)``
  plus 0.1 Gaussian noise when sampled (it stabilizes the pendulum near the
  top, it cannot swing it up), 10 clean demonstrations plus ``k`` made by
  the harness corruptions ``action-flip``, ``random-label`` and
  ``step-noise``. RM-ENT uses the linear map (standardized observation and a
  bias, the class of the expert before saturation), or with ``--features rbf``
  a 5 x 5 x 5 RBF grid (for choosing the weights too). Reported: detection as
  above, and the greedy policy's mean return over ``--episodes`` episodes,
  normalized by the scripted expert's (greedy) and the uniform policy's
  returns measured here with the same episode seeds. ``--env NAME`` runs a
  registered environment with its own expert and references instead.

Nothing here was tuned: the floor (0.01) and the squash edge (1e-3) were set
from their definitions before the first run, and every seed is an
evaluation seed. ``M`` is ``"auto"`` (the in-sample rule) and, as a second
row, the true count 10.

Usage:
    python benchmarks/rment_continuous_bounds.py --out benchmarks/results/rment-continuous-bounds

Writes ``rows.jsonl`` and ``table.txt`` to ``--out`` and prints the table.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from imitation.data.types import Trajectory

from harness import plugins
from harness.demos import generate
from harness.envs.spec import EnvSpec
from harness.features import LinearFeatures, RBFFeatures
from harness.policy import BoxPolicy
from harness.task import Task
from rment_plugin.learner import RMENT

N_CLEAN = 10
BOUNDS = ("clip", "squash")
#: State maps of the environment rows: the linear map (the expert's class
#: before saturation) or a 5 x 5 x 5 RBF grid (which can represent saturation).
FEATURES = {"linear": LinearFeatures(), "rbf": RBFFeatures(per_dim=5)}


class PDExpert(BoxPolicy):
    """The pendulum's saturating PD controller (module docstring)."""

    def __init__(self, seed: int) -> None:
        super().__init__(np.array([-2.0], np.float32), np.array([2.0], np.float32), seed=seed)

    def mean_action(self, observations: np.ndarray) -> np.ndarray:
        obs = np.asarray(observations, np.float64)
        return (-10.0 * obs[:, 1] - 2.0 * obs[:, 2])[:, None]

    def draw_action(self, observations: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        mean = self.mean_action(observations)
        return mean + 0.1 * rng.standard_normal(mean.shape)


def pd_expert(spec: EnvSpec, seed: int) -> PDExpert:
    """Expert factory of the scripted pendulum."""
    return PDExpert(seed)


class Uniform(BoxPolicy):
    """Uniform actions in the box (the random reference)."""

    def draw_action(self, observations: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(self.low, self.high, size=(len(observations), *self.low.shape))

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        return self.sample(observations)


SCRIPTED = EnvSpec("pendulum-pd", "Pendulum-v1", 200, "", "__main__:pd_expert")


def _synthetic_demos(k: int, seed: int) -> tuple[list[Trajectory], np.ndarray]:
    rng = np.random.default_rng(seed)
    demos = []
    for d in range(N_CLEAN + k):
        obs = rng.uniform(-1, 1, size=(101, 2)).astype(np.float32)
        mean = 1.2 * obs[:100, 0] - 0.6 * obs[:100, 1] + 0.1
        acts = np.clip(mean + 0.1 * rng.standard_normal(100), -1, 1)[:, None]
        if d >= N_CLEAN:
            acts = -acts
        demos.append(Trajectory(obs=obs, acts=acts.astype(np.float32), infos=None, terminal=False))
    corrupted = np.arange(N_CLEAN + k) >= N_CLEAN
    return demos, corrupted


def _synthetic_task() -> Task:
    box = gym.spaces.Box(-1, 1, (1,), np.float32)
    return Task("synthetic", gym.spaces.Box(-1, 1, (2,)), box, 100, None, 0, lambda: None)


def _detection(weights: np.ndarray, corrupted: np.ndarray) -> dict[str, Any]:
    return {
        "corrupted_at_zero": int(np.sum(weights[corrupted] == 0)),
        "corrupted": int(corrupted.sum()),
        "clean_kept": int(np.sum(weights[~corrupted] > 0)),
    }


def synthetic_rows(levels: list[int], seeds: list[int]) -> list[dict[str, Any]]:
    """Rows of the synthetic problem."""
    probe = np.random.default_rng(12345).uniform(-1, 1, size=(2000, 2)).astype(np.float32)
    expert = np.clip(1.2 * probe[:, 0] - 0.6 * probe[:, 1] + 0.1, -1, 1)
    rows = []
    for k in levels:
        for seed in seeds:
            demos, corrupted = _synthetic_demos(k, seed)
            for bounds in BOUNDS:
                for m in ("auto", N_CLEAN):
                    start = time.perf_counter()
                    fit = RMENT({"M": m, "bounds": bounds}).fit(demos, _synthetic_task(), seed=seed)
                    greedy = fit.policy.predict(probe, deterministic=True)[0][:, 0]
                    rows.append(
                        {
                            "problem": "synthetic",
                            "corruption": "mirror",
                            "k": k,
                            "seed": seed,
                            "bounds": bounds,
                            "M_option": m,
                            **_detection(np.asarray(fit.weights), corrupted),
                            "greedy_rmse": float(np.sqrt(np.mean((greedy - expert) ** 2))),
                            "fit_seconds": time.perf_counter() - start,
                        }
                    )
    return rows


def env_rows(
    spec: EnvSpec,
    corruptions: list[str],
    levels: list[int],
    seeds: list[int],
    episodes: int,
    *,
    features: str = "linear",
    bounds_rules: tuple[str, ...] = BOUNDS,
    masses: tuple[Any, ...] = ("auto", N_CLEAN),
) -> list[dict[str, Any]]:
    """Rows of a Box-action environment, its returns normalized against the references."""
    space = spec.spaces[1]
    random_return = float(
        spec.evaluate(
            Uniform(space.low, space.high, seed=0), episodes=episodes, seed=10_000
        ).returns.mean()
    )
    expert_return = float(
        spec.evaluate(spec.load_expert(0), episodes=episodes, seed=10_000).returns.mean()
    )
    task = spec.task()
    rows = []
    for seed in seeds:
        clean = generate(spec, N_CLEAN, seed=seed)
        for name in corruptions:
            for k in levels:
                data = plugins.make_corruption(name).apply(clean, spec, k, seed=seed)
                for bounds in bounds_rules:
                    for m in masses:
                        start = time.perf_counter()
                        feature_map = FEATURES[features]
                        options = {
                            "M": m,
                            "bounds": bounds,
                            "features": feature_map,
                            "select_features": feature_map,
                        }
                        fit = RMENT(options).fit(data.trajectories, task, seed=seed)
                        seconds = time.perf_counter() - start
                        returns = spec.evaluate(
                            fit.policy, episodes=episodes, seed=10_000 + seed
                        ).returns
                        mean = float(returns.mean())
                        rows.append(
                            {
                                "problem": spec.name
                                if features == "linear"
                                else f"{spec.name}/{features}",
                                "corruption": name,
                                "k": k,
                                "seed": seed,
                                "bounds": bounds,
                                "M_option": m,
                                **_detection(np.asarray(fit.weights), data.corrupted),
                                "return": mean,
                                "normalized": (mean - random_return)
                                / (expert_return - random_return),
                                "random_return": random_return,
                                "expert_return": expert_return,
                                "fit_seconds": seconds,
                            }
                        )
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    """One line per (problem, corruption, k, M, bounds): totals over seeds."""
    keys = sorted(
        {(r["problem"], r["corruption"], r["k"], str(r["M_option"]), r["bounds"]) for r in rows}
    )
    references = sorted(
        {(r["problem"], r["random_return"], r["expert_return"]) for r in rows if "return" in r}
    )
    lines = [
        f"# {problem}: uniform policy {random:.1f}, expert {expert:.1f} (mean return, "
        "the same episode seeds)"
        for problem, random, expert in references
    ]
    lines += [
        f"{'problem':<12} {'corruption':<13} {'k':>2} {'M':>4} {'bounds':<6} {'N':>2} "
        f"{'corr@0':>8} {'clean kept':>10} {'rmse|ret':>10} {'fit s':>6}"
    ]
    for problem, corruption, k, m, bounds in keys:
        cell = [
            r
            for r in rows
            if (r["problem"], r["corruption"], r["k"], str(r["M_option"]), r["bounds"])
            == (problem, corruption, k, m, bounds)
        ]
        zero = sum(r["corrupted_at_zero"] for r in cell)
        total = sum(r["corrupted"] for r in cell)
        kept = sum(r["clean_kept"] for r in cell)
        quality = np.mean([r.get("greedy_rmse", r.get("return")) for r in cell])
        digits = 3 if problem == "synthetic" else 1
        lines.append(
            f"{problem:<12} {corruption:<13} {k:>2} {m:>4} {bounds:<6} {len(cell):>2} "
            f"{zero:>3}/{total:<4} {kept:>4}/{N_CLEAN * len(cell):<5} {quality:>10.{digits}f} "
            f"{np.mean([r['fit_seconds'] for r in cell]):>6.2f}"
        )
    return "\n".join(lines)


def _join(values: list[int]) -> str:
    return " ".join(str(v) for v in values)


def main() -> None:
    """Run both problems and write the rows and the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--levels", type=int, nargs="+", default=[2, 4, 6])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--env", default=None, help="a registered Box-action environment")
    parser.add_argument(
        "--corruptions", nargs="+", default=["action-flip", "random-label", "step-noise"]
    )
    parser.add_argument("--features", choices=sorted(FEATURES), default="linear")
    parser.add_argument("--bounds", nargs="+", choices=BOUNDS, default=list(BOUNDS))
    parser.add_argument("--masses", nargs="+", default=["auto", str(N_CLEAN)])
    parser.add_argument("--no-synthetic", action="store_true")
    parser.add_argument(
        "--from-rows", action="store_true", help="rewrite the table from --out's rows.jsonl"
    )
    args = parser.parse_args()
    rows_file = args.out / "rows.jsonl"
    if args.from_rows:
        rows = [json.loads(line) for line in rows_file.read_text().splitlines()]
    else:
        spec = SCRIPTED if args.env is None else plugins.get_env(args.env)
        rows = [] if args.no_synthetic else synthetic_rows(args.levels, args.seeds)
        rows += env_rows(
            spec,
            args.corruptions,
            args.levels,
            args.seeds,
            args.episodes,
            features=args.features,
            bounds_rules=tuple(args.bounds),
            masses=tuple(m if m == "auto" else int(m) for m in args.masses),
        )
        args.out.mkdir(parents=True, exist_ok=True)
        with rows_file.open("w") as handle:
            for row in rows:
                handle.write(json.dumps(row) + "\n")
    text = table(rows)
    header = (
        f"# python benchmarks/rment_continuous_bounds.py --levels {_join(args.levels)} "
        f"--seeds {_join(args.seeds)} --episodes {args.episodes}"
        + ("" if args.env is None else f" --env {args.env}")
        + f" --features {args.features} --bounds {' '.join(args.bounds)}"
        + f" --masses {' '.join(args.masses)} --corruptions {' '.join(args.corruptions)}"
        + (" --no-synthetic" if args.no_synthetic else "")
        + " (corr@0: corrupted demonstrations at weight 0; "
        "rmse|ret: greedy-action RMSE on synthetic, mean greedy return on the environment; "
        "normalized returns are in rows.jsonl)\n"
    )
    (args.out / "table.txt").write_text(header + text + "\n")
    print(header + text)


if __name__ == "__main__":
    main()
