"""Summarize study.jsonl: for each criterion, the mean closed-loop return of the map it picks."""

import collections
import json
import sys

rows = [json.loads(line) for f in sys.argv[1:] for line in open(f)]
crit = ["mean", "median", "trim10", "floored", "demo_median", "mse", "mse_median"]
lower = {"mse", "mse_median"}
by = collections.defaultdict(list)
for r in rows:
    by[r["env"]].append(r)
HEADER = (
    "env, seeds | mean normalized return of the linear map, the task map, the better of the"
    " two per seed | per criterion: mean normalized return of the map it picks (seeds where"
    " it picks linear)"
)
print(HEADER)
tot = collections.Counter()
for env, rs in by.items():
    lin = sum(r["linear"]["normalized"] for r in rs) / len(rs)
    tsk = sum(r["task"]["normalized"] for r in rs) / len(rs)
    best = sum(max(r["linear"]["normalized"], r["task"]["normalized"]) for r in rs) / len(rs)
    line = f"{env:24s} {len(rs):2d} lin {lin:.3f} task {tsk:.3f} oracle {best:.3f} |"
    for c in crit:
        got = 0
        nlin = 0
        for r in rs:
            a, b = r["linear"][c], r["task"][c]
            pick_lin = a < b if c in lower else a > b
            nlin += pick_lin
            got += r["linear"]["normalized"] if pick_lin else r["task"]["normalized"]
        line += f" {c} {got / len(rs):.3f} ({nlin})"
        tot[c] += got / len(rs)
    print(line)
print("sum over the envs:", {c: round(v, 3) for c, v in tot.items()})
