"""Scratch (development seeds): how RM-ENT's rules decide trust on Box actions, every corruption.

Usage:
    python trust.py ENVS SEEDS CORRUPTIONS LEVELS OUT VARIANT_JSON...

ENVS, SEEDS, CORRUPTIONS and LEVELS are comma lists ("none" is the clean cell, k = 0); each
VARIANT_JSON is {"name": ..., "options": {RM-ENT options}} with an optional "patch" holding
"median" (the cross-fitted rule scores each demonstration by its length times the median of its
held-out per-step log-likelihoods instead of their total) and/or "chosen" (trust is decided with
the map that choose_features takes on every demonstration, by the Box statistic, instead of the
task's map) and/or "marginal" (chance is the log-density per step of the state-free Gaussian
fitted to all the actions, floored, instead of the uniform density over the box). Fits only,
no closed loop: one JSON line per (env, seed, corruption, k, variant) with the trusted count,
corrupted demonstrations kept, clean ones dropped, AUROC and weights. Resumable.
InvertedPendulum is the scratch spec of ../../rment-unnamed-tasks (genplug on sys.path).
"""

import json
import sys

sys.path.insert(0, "/work/runs/gen")  # genplug: benchmarks/results/rment-unnamed-tasks/README.md
import genplug
import numpy as np

from harness import plugins
from harness.demos import generate
from harness.detection import detection_metrics
from rment_plugin import choice, crossfit, learner, trust
from rment_plugin.crossfit import HeldOut
from rment_plugin.gaussian import GaussianModel, _gaussian_log_density

original_get_env = plugins.get_env
plugins.get_env = lambda name: genplug.SPECS.get(name) or original_get_env(name)
plain_heldout = trust.heldout


def median_heldout(data, trusted, settings, *, seed, tally=None, full=None):
    """``crossfit.heldout`` with each total replaced by length x median held-out step."""
    trusted = np.asarray(trusted, dtype=bool)
    folds = crossfit.trusted_folds(trusted, settings.folds, seed)
    if full is None:
        full = crossfit.fit_policy(data, trusted, settings, tally=tally)
    ll = settings.model.transition_log_likelihoods(data, full.params)
    for held in folds:
        fit = crossfit.fit_policy(data, trusted & ~held, settings, start=full.params, tally=tally)
        rows = held[data.demo]
        ll[rows] = settings.model.transition_log_likelihoods(data, fit.params)[rows]
    if not folds:
        ll[trusted[data.demo]] = settings.model.chance(data)
    medians = np.array([np.median(ll[data.demo == d]) for d in range(data.n_demos)])
    return HeldOut(totals=medians * data.lengths, full=full)


plain_crossfit = learner.RMENT._crossfit


def chosen_trust_map(self, demos, maps, policy_maps, trust_name, stack, model, **kw):
    """``RMENT._crossfit``, trust decided with the map ``choose_features`` takes on all demos."""
    if len(maps) > 1:
        trust_name = choice.choose_features(
            demos,
            np.ones(len(demos), bool),
            maps,
            stack,
            self.options.select_l2,
            self.options.length,
            seed=kw["seed"],
            model=model,
            statistic=choice.BOX_STATISTIC,
        )[0]
    return plain_crossfit(self, demos, maps, policy_maps, trust_name, stack, model, **kw)


box_chance = GaussianModel.chance


def marginal_chance(self, data):
    """The log-density per step of the state-free Gaussian fitted to all the actions."""
    y, log_jacobian = self.to_model_space(data.actions)
    mu = y.mean(axis=0)
    cov = self.floored(np.atleast_2d(np.cov((y - mu).T, bias=True)))
    return float(np.mean(_gaussian_log_density(y - mu, cov) - log_jacobian))


def main() -> None:
    envs, seeds = sys.argv[1].split(","), [int(s) for s in sys.argv[2].split(",")]
    corruptions, levels = sys.argv[3].split(","), [int(k) for k in sys.argv[4].split(",")]
    out, variants = sys.argv[5], [json.loads(v) for v in sys.argv[6:]]
    done = set()
    try:
        for line in open(out):
            r = json.loads(line)
            done.add((r["env"], r["seed"], r["corruption"], r["k"], r["variant"]))
    except FileNotFoundError:
        pass
    with open(out, "a") as f:
        for env in envs:
            spec = plugins.get_env(env)
            for seed in seeds:
                clean = generate(spec, 10, seed=seed)
                for corruption in corruptions:
                    for k in [0] if corruption == "none" else levels:
                        todo = [
                            v for v in variants if (env, seed, corruption, k, v["name"]) not in done
                        ]
                        if not todo:
                            continue
                        if k:
                            demos = plugins.make_corruption(corruption).apply(
                                clean, spec, k, seed=seed
                            )
                            bad = np.asarray(demos.corrupted, bool)
                        else:
                            demos, bad = clean, np.zeros(10, bool)
                        for v in todo:
                            patch = v.get("patch", "")
                            trust.heldout = median_heldout if "median" in patch else plain_heldout
                            chosen = chosen_trust_map if "chosen" in patch else plain_crossfit
                            learner.RMENT._crossfit = chosen
                            marginal = "marginal" in patch
                            GaussianModel.chance = marginal_chance if marginal else box_chance
                            fitter = plugins.make_learner("rment", v["options"])
                            res = fitter.fit(list(demos.trajectories), spec.task(), seed=seed)
                            w = np.asarray(res.weights)
                            rec = {
                                "env": env,
                                "seed": seed,
                                "corruption": corruption,
                                "k": k,
                                "variant": v["name"],
                                "M": float((w > 0).sum()),
                                "bad_kept": int(((w > 0) & bad).sum()),
                                "clean_dropped": int(((w <= 0) & ~bad).sum()),
                                "auroc": detection_metrics(w, bad).auroc,
                                "features": res.diagnostics["features"],
                                "weights": w.tolist(),
                            }
                            f.write(json.dumps(rec) + "\n")
                            f.flush()


if __name__ == "__main__":
    main()
