"""Development seeds: RM-ENT's in-sample Box rule with and without the larger-group step (0.9.0).

Usage:
    python larger_group.py ENVS SEEDS CORRUPTIONS LEVELS OUT VARIANTS

ENVS, SEEDS, CORRUPTIONS and LEVELS are comma lists ("none" is the clean cell, k = 0;
"control" is 10 random-policy rollouts and no clean demonstration); VARIANTS is a comma list of
"in-sample" (the search's best set, as rment-plugin 0.8.0 chose it) and "larger-group" (0.9.0's
``solve_auto``). RM-ENT's defaults otherwise (``M = "auto"``, ``trust = "auto"``: the in-sample
rule on Box actions). Fits only, no closed loop: one JSON line per (env, seed, corruption, k,
variant) with the trusted count, corrupted demonstrations kept, clean ones dropped, AUROC, the
``groups`` diagnostic and the weights. Resumable.
"""

import functools
import json
import sys

import numpy as np

from harness import plugins
from harness.demos import generate
from harness.detection import detection_metrics
from harness.sweep.worker import _no_demonstrations
from rment_plugin import auto_m, learner
from rment_plugin.solver import Search

larger_group = auto_m.solve_auto


def search_only(data, settings, *, seed=0, model=auto_m.MAX_ENT):
    """The in-sample rule without the larger-group step: the search's best set."""
    step = auto_m.BeatsUniform(baseline=-model.chance(data), l2=settings.l2, model=model)
    return Search(data, step, settings, seed, model).run()


RULES = {"in-sample": search_only, "larger-group": larger_group}


def datasets(spec, seed, corruption, levels, clean, wanted):
    """Yield (k, demonstrations, corrupted mask) of one cell's levels that ``wanted(k)`` accepts.

    ``clean()`` returns the seed's 10 clean demonstrations (cached by the caller: one rollout
    per env and seed, however many corruptions use it).
    """
    if corruption == "control":
        if wanted(10):
            empty = _no_demonstrations(spec, seed)
            demos = plugins.make_corruption("random").apply(empty, spec, 10, seed=seed)
            yield 10, demos, np.asarray(demos.corrupted, bool)
        return
    if corruption == "none":
        if wanted(0):
            yield 0, clean(), np.zeros(10, bool)
        return
    for k in filter(wanted, levels):
        demos = plugins.make_corruption(corruption).apply(clean(), spec, k, seed=seed)
        yield k, demos, np.asarray(demos.corrupted, bool)


def remaining(done, variants, cell, k):
    """The variants of ``cell`` (env, seed, corruption) at level ``k`` not yet in ``done``."""
    return [v for v in variants if (*cell, k, v) not in done]


def main() -> None:
    envs, seeds = sys.argv[1].split(","), [int(s) for s in sys.argv[2].split(",")]
    corruptions, levels = sys.argv[3].split(","), [int(k) for k in sys.argv[4].split(",")]
    out, variants = sys.argv[5], sys.argv[6].split(",")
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
                clean = functools.cache(functools.partial(generate, spec, 10, seed=seed))
                for corruption in corruptions:
                    todo = functools.partial(remaining, done, variants, (env, seed, corruption))
                    cells = datasets(spec, seed, corruption, levels, clean, todo)
                    for k, demos, bad in cells:
                        for variant in todo(k):
                            learner.solve_auto = RULES[variant]
                            res = plugins.make_learner("rment", {}).fit(
                                list(demos.trajectories), spec.task(), seed=seed
                            )
                            w = np.asarray(res.weights)
                            rec = {
                                "env": env,
                                "seed": seed,
                                "corruption": corruption,
                                "k": k,
                                "variant": variant,
                                "M": float((w > 0).sum()),
                                "bad_kept": int(((w > 0) & bad).sum()),
                                "clean_dropped": int(((w <= 0) & ~bad).sum()),
                                "auroc": detection_metrics(w, bad).auroc,
                                "groups": res.diagnostics["groups"],
                                "weights": w.tolist(),
                            }
                            f.write(json.dumps(rec) + "\n")
                            f.flush()


if __name__ == "__main__":
    main()
