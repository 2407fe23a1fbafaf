"""Scratch (development seeds only): which held-out criterion predicts the closed-loop better map?

Per (env, seed): 10 clean demonstrations; RM-ENT with M = 10 on the linear map and on the
task's map (widened, as the policy uses it), each evaluated greedily; and for each map the
2-fold held-out per-transition log-likelihoods and clipped greedy-action errors, from which
several criteria are computed.
"""

import json
import sys

sys.path.insert(0, "/work/runs/gen")  # genplug: benchmarks/results/rment-unnamed-tasks/README.md
import genplug
import numpy as np

from harness import plugins
from harness.demos import generate
from harness.evaluation import evaluate
from harness.features import LinearFeatures
from rment_plugin.crossfit import FitSettings, fit_policy, trusted_folds
from rment_plugin.data import stack_box_demos, stack_observations
from rment_plugin.gaussian import GaussianModel

orig = plugins.get_env
plugins.get_env = lambda name: genplug.SPECS.get(name) or orig(name)
envs, seeds, out = sys.argv[1].split(","), [int(s) for s in sys.argv[2].split(",")], sys.argv[3]
episodes = int(sys.argv[4]) if len(sys.argv) > 4 else 20
done = set()
try:
    done = {(json.loads(row)["env"], json.loads(row)["seed"]) for row in open(out)}
except FileNotFoundError:
    pass
with open(out, "a") as f:
    for env in envs:
        for seed in seeds:
            if (env, seed) in done:
                continue
            spec = plugins.get_env(env)
            task = spec.task(0)
            demos = list(generate(spec, 10, seed=seed).trajectories)
            space = task.action_space
            model = GaussianModel(space.low.ravel(), space.high.ravel())
            rec = {"env": env, "seed": seed}
            maps = {"linear": LinearFeatures(), "task": task.features.widened(2.0)}
            trusted = np.ones(len(demos), bool)
            for name, fmap in maps.items():
                fitted = fmap.fit(stack_observations(demos))
                data = stack_box_demos(demos, fitted, model.low, model.high)
                settings = FitSettings(l2=1e-5, length="average", folds=2, model=model)
                ll = np.empty(len(data.actions))
                err = np.empty(len(data.actions))
                for held in trusted_folds(trusted, 2, seed):
                    fit = fit_policy(data, trusted & ~held, settings)
                    rows = held[data.demo]
                    ll[rows] = model.transition_log_likelihoods(data, fit.params)[rows]
                    y, _ = model.to_model_space(data.actions)
                    mean = np.clip(data.features @ fit.params.mean_map, -1, 1)
                    err[rows] = ((mean - y) ** 2).sum(axis=1)[rows]
                chance = model.chance(data)
                rec[name] = {
                    "mean": float(ll.mean()),
                    "median": float(np.median(ll)),
                    "trim10": float(np.mean(np.sort(ll)[int(0.1 * len(ll)) :])),
                    "floored": float(np.maximum(ll, chance).mean()),
                    "demo_median": float(np.median(data.per_demo(ll) / data.lengths)),
                    "mse": float(err.mean()),
                    "mse_median": float(np.median(err)),
                }
                learner = plugins.make_learner("rment", {"M": 10, "feature_choice": name})
                res = learner.fit(demos, task, seed=seed)
                ev = evaluate(res.policy, spec, episodes=episodes, seed=seed + 1000)
                rec[name]["normalized"] = (
                    float(ev.normalized) if hasattr(ev, "normalized") else None
                )
                rec[name]["features"] = res.diagnostics["features"]
            f.write(json.dumps(rec) + "\n")
            f.flush()
            print(json.dumps(rec), flush=True)
