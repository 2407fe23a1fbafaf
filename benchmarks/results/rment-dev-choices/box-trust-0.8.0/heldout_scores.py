"""Scratch (development seeds): the median variant's held-out scores, clean against corrupted.

Usage: python heldout_scores.py > heldout_scores.txt

Per cell, the per-step scores of every demonstration in the cross-fitted rule's last round with
trust.py's median patch (the "scores" diagnostic: held-out median step, nats), sorted, and how
many of each kind were trusted, and how many the split dropped as a second group.
"""

import numpy as np
import trust  # this directory's trust.py: its median patch and the scratch env lookup

from harness import plugins
from harness.demos import generate
from rment_plugin import trust as rule

CELLS = [
    ("lunarlander-continuous", "none", 0, 101),
    ("lunarlander-continuous", "random-label", 4, 100),
    ("lunarlander-continuous", "action-flip", 8, 100),
    ("pendulum", "action-flip", 8, 100),
    ("pendulum", "structured-adversary", 8, 100),
]

rule.heldout = trust.median_heldout
for env, corruption, k, seed in CELLS:
    spec = plugins.get_env(env)
    demos = generate(spec, 10, seed=seed)
    bad = np.zeros(10, bool)
    if k:
        demos = plugins.make_corruption(corruption).apply(demos, spec, k, seed=seed)
        bad = np.asarray(demos.corrupted, bool)
    fitter = plugins.make_learner("rment", {"trust": "crossfit"})
    result = fitter.fit(list(demos.trajectories), spec.task(), seed=seed)
    scores, kept = np.asarray(result.diagnostics["scores"]), np.asarray(result.weights) > 0
    dropped = result.diagnostics["split_dropped"]
    print(
        f"{env} {corruption} k={k} seed={seed}: chance {result.diagnostics['uniform_score']:.2f},"
    )
    print(f"  {dropped} dropped as the smaller coherent group")
    print(f"  clean     {np.round(np.sort(scores[~bad]), 2).tolist()}, {kept[~bad].sum()} kept")
    if k:
        print(f"  corrupted {np.round(np.sort(scores[bad]), 2).tolist()}, {kept[bad].sum()} kept")
