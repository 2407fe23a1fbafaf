"""Scratch (dev seeds): how often does one demonstration more or less flip the Box map choice?

Usage: python stability.py ENV SEEDS OUT (0.8.0's choice on 10 clean demonstrations, and on
each 9 of them, with 2 folds and with 5).
"""

import functools
import json
import sys

import numpy as np

from harness import plugins
from harness.demos import generate
from harness.features import LinearFeatures
from rment_plugin import choice
from rment_plugin.choice import BOX_STATISTIC, choose_features
from rment_plugin.data import stack_box_demos
from rment_plugin.gaussian import GaussianModel
from rment_plugin.options import RMENTOptions

env, seeds, out = sys.argv[1], [int(s) for s in sys.argv[2].split(",")], sys.argv[3]
with open(out, "a") as f:
    for seed in seeds:
        spec = plugins.get_env(env)
        task = spec.task(0)
        demos = list(generate(spec, 10, seed=seed).trajectories)
        space = task.action_space
        model = GaussianModel(space.low.ravel(), space.high.ravel())
        stack = functools.partial(stack_box_demos, demos, low=model.low, high=model.high)
        maps = {"linear": LinearFeatures(), "task": task.features.widened(2.0)}
        rec = {"env": env, "seed": seed}
        chosen = functools.partial(
            choose_features,
            demos,
            options=maps,
            stack=stack,
            l2=RMENTOptions().l2,
            length="average",
            seed=seed,
            model=model,
            statistic=BOX_STATISTIC,
        )
        for folds in (2, 5):
            choice.CHOICE_FOLDS = folds  # the module constant choose_features reads
            full = chosen(np.ones(10, bool))[0]
            subs = [chosen(np.arange(10) != d)[0] for d in range(10)]
            rec[f"folds{folds}"] = {"full": full, "flips": sum(s != full for s in subs)}
        f.write(json.dumps(rec) + "\n")
        f.flush()
        print(json.dumps(rec), flush=True)
