#!/usr/bin/env python3
"""The mean episode reward by term, per density and controller row, as a Markdown table.

Reads a `results.json` written by `cargo run --release --example compare` (its episodes carry
`reward_terms`, which sum to `total_reward`) and prints, for each density, one line per row
(PASAC rows pooled over their training seeds): the six terms, their total and its gap to the
MPC on the same episodes. RESULTS.md quotes it:

    python3 scripts/terms_table.py results/results.json
"""

import json
import sys
from collections import defaultdict

TERMS = ["leader_gap", "follower_gap", "speed", "jerk", "lane_change", "collision"]
LABELS = {"tlacc": "MPC", "acc": "ACC", "rule": "rule-based"}
ORDER = {"pasac": 0, "tlacc": 1, "acc": 2, "rule": 3}


def label(name):
    if name.startswith("pasac"):
        return "PASAC" + name[len("pasac"):]
    return LABELS.get(name, name)


def main(path):
    with open(path, encoding="utf-8") as f:
        res = json.load(f)
    groups = defaultdict(list)
    for e in res["episodes"]:
        if e.get("reward_terms") is None:
            sys.exit(f"{path}: episodes without reward_terms (written before the split)")
        groups[(e["density"], e["controller"])].append(e)
    mean = lambda eps, f: sum(f(e) for e in eps) / len(eps)
    print("| density | controller | " + " | ".join(t.replace("_", " ") for t in TERMS) + " | total | total - MPC |")
    print("|" + "---|" * (len(TERMS) + 4))
    key = lambda k: (k[0] != 0.11, k[0], ORDER.get(k[1].split("-")[0], 9), k[1])
    for d, c in sorted(groups, key=key):
        eps = groups[(d, c)]
        terms = [mean(eps, lambda e, t=t: e["reward_terms"][t]) for t in TERMS]
        total = mean(eps, lambda e: e["total_reward"])
        mpc = groups.get((d, "tlacc"))
        gap = f"{total - mean(mpc, lambda e: e['total_reward']):+.2f}" if mpc else "-"
        print(f"| {d:.2f} | {label(c)} | " + " | ".join(f"{t:.2f}" for t in terms) + f" | {total:.2f} | {gap} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/results.json")
