"""Summarize larger_group.py's rows per cell and variant: seeds right, corrupted kept, clean lost.

Usage: python summary.py rows.jsonl > summary.txt
"""

import collections
import json
import sys

rows = [json.loads(line) for line in open(sys.argv[1])]
cells = collections.defaultdict(lambda: collections.defaultdict(list))
for r in rows:
    cells[(r["env"], r["corruption"], r["k"])][r["variant"]].append(r)
variants = ["in-sample", "larger-group"]
header = (f"{v}: seeds right, corrupted kept, clean dropped" for v in variants)
print("cell | " + " | ".join(header))
changed = []
for key in sorted(cells):
    parts = []
    for v in variants:
        rs = cells[key][v]
        right = sum(r["bad_kept"] == 0 and r["clean_dropped"] == 0 for r in rs)
        kept = sum(r["bad_kept"] for r in rs)
        dropped = sum(r["clean_dropped"] for r in rs)
        parts.append(f"{right}/{len(rs)}, {kept}, {dropped}")
    print(f"{key[0]} {key[1]} k={key[2]} | " + " | ".join(parts))
    by_seed = {v: {r["seed"]: r for r in cells[key][v]} for v in variants}
    for seed, a in sorted(by_seed["in-sample"].items()):
        b = by_seed["larger-group"].get(seed)
        if b is not None and a["weights"] != b["weights"]:
            changed.append((key, seed, a, b))
print()
print(f"cells x seeds whose weights the larger-group step changed: {len(changed)}")
for key, seed, a, b in changed:
    groups = b.get("groups", b.get("groups_all_solves"))
    print(
        f"  {key[0]} {key[1]} k={key[2]} seed {seed}: corrupted kept {a['bad_kept']} -> "
        f"{b['bad_kept']}, clean dropped {a['clean_dropped']} -> {b['clean_dropped']}, "
        f"groups {groups}"
    )
