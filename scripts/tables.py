#!/usr/bin/env python3
"""Tables 3 and 4 of a `compare` run (its `results.json`) as the Markdown table RESULTS.md quotes:
ours beside the paper's, the intervals over training seeds for PASAC (marked *), over episodes
otherwise, and the paired reward difference against the MPC on the same traffic seeds:

    python3 scripts/tables.py results/results.json
"""

import json
import sys

LABEL = {"pasac": "PASAC", "tlacc": "MPC", "acc": "ACC", "rule": "rule-based"}


def pm(mean, hw, star=""):
    if mean is None:
        return ""
    return f"{mean:.2f}" + (f" ± {hw:.2f}" if hw is not None else "") + star


def main(path: str) -> None:
    with open(path, encoding="utf-8") as f:
        results = json.load(f)
    print(
        "| density | controller | collisions | avg speed (m/s) | lane changes (per episode) "
        "| reward (cost) | vs MPC | paired diff. vs MPC | reward ± over episodes |"
    )
    print("|" + "---|" * 9)
    rows = results["table_rows"]
    densities = []
    for r in rows:
        if r["density"] not in densities:
            densities.append(r["density"])
    for d in sorted(densities, key=lambda x: (x != 0.11, x)):
        for r in (r for r in rows if r["density"] == d):
            ours = r["source"] == "ours"
            star = "*" if r.get("interval") == "training_seeds" else ""
            c = r["controller"]
            name = "PASAC" + c[len("pasac"):] if c.startswith("pasac") else LABEL.get(c, c)
            if ours and r.get("seeds"):
                name += f", ours ({r['seeds']} seeds)"
            else:
                name += ", ours" if ours else ", paper"
            if ours:
                coll = f"{r['collisions']}/{r['episodes']}"
                lc = f"{r['lane_changes_total']} ({r['lane_changes_mean']:.2f})"
            else:
                coll = f"{r['collision_pct']:g}%"
                lc = f"{r['lane_changes_total']} ({r['lane_changes_total'] / 100:.2f})"
            diff = "" if r["reward_diff_pct"] is None else f"{r['reward_diff_pct']:+.1f}%"
            print(
                f"| {d:.2f} | {name} | {coll} | {pm(r['avg_speed'], r['avg_speed_ci95'], star)} "
                f"| {lc} | {pm(r['reward'], r['reward_ci95'], star)} | {diff} "
                f"| {pm(r.get('paired_diff'), r.get('paired_diff_ci95'), star)} "
                f"| {pm(r['reward'], r.get('reward_ci95_episodes')) if ours else ''} |"
            )


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/results.json")
