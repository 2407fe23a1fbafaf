"""Summarize trust.py's rows: per (env, corruption, k) and rule, cells exactly right and the counts.

Usage: python summary.py rows.jsonl > summary.txt
"""

import collections
import json
import sys

rows = [json.loads(line) for path in sys.argv[1:] for line in open(path)]
cells = collections.defaultdict(lambda: collections.defaultdict(list))
for r in rows:
    cells[(r["env"], r["corruption"], r["k"])][r["variant"]].append(r)
rules = sorted({r["variant"] for r in rows})
print(
    "env, corruption, k | per rule: seeds, seeds with every corrupted demonstration at weight 0"
    " and every clean one kept, corrupted kept, clean dropped (summed over the seeds)"
)
for key in sorted(cells):
    line = f"{key[0]:24s} {key[1]:21s} k={key[2]} |"
    for rule in rules:
        rs = cells[key].get(rule, [])
        if rs:
            exact = sum(r["bad_kept"] == 0 and r["clean_dropped"] == 0 for r in rs)
            kept = sum(r["bad_kept"] for r in rs)
            dropped = sum(r["clean_dropped"] for r in rs)
            line += f" {rule} {len(rs)} {exact} {kept} {dropped} |"
    print(line)
