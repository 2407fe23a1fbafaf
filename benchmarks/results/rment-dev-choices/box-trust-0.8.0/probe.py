"""Scratch (development seed 100): the Pendulum adversary and the LunarLanderContinuous expert.

Usage: python probe.py > probe.txt
"""

import numpy as np

from harness import plugins
from harness.demos import generate

pendulum = plugins.get_env("pendulum")
clean = generate(pendulum, 10, seed=100)
demos = plugins.make_corruption("structured-adversary").apply(clean, pendulum, 4, seed=100)
print("Pendulum, seed 100, 10 clean + 4 structured-adversary rollouts")
for i, (t, bad) in enumerate(zip(demos.trajectories, demos.corrupted, strict=True)):
    a, o = np.asarray(t.acts).ravel(), np.asarray(t.obs)
    print(
        f"  {i:2d} corrupted={bool(bad)!s:5s} steps={len(a)} mean|a|={np.abs(a).mean():.2f}"
        f" mean cos(theta)={o[:, 0].mean():.2f} mean|theta_dot|={np.abs(o[:, 2]).mean():.2f}"
    )
for options in ({}, {"M": 10}):
    result = plugins.make_learner("rment", options).fit(
        list(demos.trajectories), pendulum.task(), seed=100
    )
    print(f"  RM-ENT {options or 'defaults'}: weights {np.round(result.weights, 2).tolist()}")
    print(f"    per-step log-likelihoods {np.round(result.diagnostics['scores'], 2).tolist()}")
    print(f"    chance {result.diagnostics['uniform_score']:.3f}")

lander = plugins.get_env("lunarlander-continuous")
acts = np.concatenate([t.acts for t in generate(lander, 10, seed=100).trajectories])
print("LunarLanderContinuous, seed 100, the expert's 10 demonstrations")
print(f"  steps {len(acts)}; main engine off (a0 < 0): {np.mean(acts[:, 0] < 0):.3f}")
print(f"  lateral engines off (|a1| < 0.5): {np.mean(np.abs(acts[:, 1]) < 0.5):.3f}")
