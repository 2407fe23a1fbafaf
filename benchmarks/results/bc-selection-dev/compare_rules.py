"""Dev: compare BC selection rules on development seeds (not the evaluation seeds 0..4).

Usage: python compare_rules.py ENVS RULES SEEDS [OPTIONS_JSON], e.g.
    python compare_rules.py gridworld final,demo-accuracy 100,101,102
"""

import json
import sys
import time

import numpy as np

from harness import plugins
from harness.demos import generate
from harness.envs import gridworld
from harness.evaluation import evaluate
from harness.learners.bc import BC

envs = sys.argv[1].split(",")
rules = sys.argv[2].split(",")
seeds = [int(s) for s in sys.argv[3].split(",")]
extra = json.loads(sys.argv[4]) if len(sys.argv) > 4 else {}
for env in envs:
    spec = plugins.get_env(env)
    for rule in rules:
        out = []
        for seed in seeds:
            demos = generate(spec, 10, seed=seed)
            t = time.time()
            r = BC({"selection": rule, **extra}).fit(demos.trajectories, spec.task(), seed=seed)
            ev = evaluate(r.policy, spec, episodes=20, seed=seed)
            n = spec.reference.normalize(ev.mean)
            out.append(n)
            acc = gridworld.greedy_accuracy(r.policy) if env == "gridworld" else float("nan")
            print(
                f"{env} {rule} seed {seed}: norm {n:.3f} ret {ev.mean:.1f} "
                f"best {r.diagnostics['best_batch']} acc {acc:.2f} "
                f"valacc {[round(a, 2) for a in r.diagnostics['accuracy']]} "
                f"{time.time() - t:.0f}s",
                flush=True,
            )
        print(f"== {env} {rule} mean {np.mean(out):.3f} min {np.min(out):.3f}", flush=True)
