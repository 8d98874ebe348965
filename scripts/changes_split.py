#!/usr/bin/env python3
"""A config's validation episodes split by how many lane changes each made (issue 27, round 26).

For each flow's folder of 200-episode validation CSVs (results/tuning/v200, v200-d0.05,
v200-d0.20, written by scripts/revalidate.py), pools the config's runs (one CSV per tuning seed)
and prints the share of episodes with 0, 1, 2, 3 and 4+ changes beside TLACC's on the same
episodes, the mean changes an episode, and the config's mean reward minus TLACC's on the same
episode, by the config's count, then by who changed lanes at all (it, TLACC, both, neither):
the share of episodes, the mean difference there, and its part of the mean difference; the
episodes where both changed by the two counts (round 27's evidence). Last,
the floor under the count with the config's choice of episodes kept: the share of episodes in
which it changed lanes at all (what the count would be with one change in each), beside TLACC's.

    python3 scripts/changes_split.py t95-t94-dead-zone
"""
import argparse
import collections
import csv
import glob
import os

FLOWS = [("0.11", "v200"), ("0.05", "v200-d0.05"), ("0.20", "v200-d0.20")]


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", help="the config's name, as in its CSVs' <config>__seed<S>__100k.csv")
    ap.add_argument("--root", default="results/tuning", help="where the v200* folders are")
    args = ap.parse_args()
    for flow, folder in FLOWS:
        d = os.path.join(args.root, folder)
        runs = sorted(glob.glob(os.path.join(d, f"{args.config}__seed*__100k.csv")))
        if not runs:
            print(f"{flow} veh/s: no runs of {args.config} in {d}")
            continue
        tlacc = {r["seed"]: r for r in read(os.path.join(d, "tlacc.csv"))}
        # Each episode once: its changes, TLACC's on the same traffic, and its reward minus TLACC's.
        episodes = []
        for run in runs:
            for r in read(run):
                t = tlacc[r["seed"]]
                episodes.append((int(r["lane_changes"]), int(t["lane_changes"]),
                                 float(r["total_reward"]) - float(t["total_reward"])))
        n = len(episodes)
        changes = sum(a for a, _, _ in episodes)
        share = collections.Counter()
        diff = collections.defaultdict(list)
        cross = collections.defaultdict(list)
        pairs = collections.defaultdict(list)
        for a, b, dr in episodes:
            share[min(a, 4)] += 1
            diff[min(a, 4)].append(dr)
            cross[(a > 0, b > 0)].append(dr)
            if a > 0 and b > 0:
                pairs[(min(a, 3), min(b, 3))].append(dr)
        t_share = collections.Counter(min(int(r["lane_changes"]), 4) for r in tlacc.values())
        t_changes = sum(int(r["lane_changes"]) for r in tlacc.values()) / len(tlacc)
        print(f"{flow} veh/s, {len(runs)} runs x {n // len(runs)} episodes: "
              f"{changes / n:.2f} changes an episode (TLACC {t_changes:.2f})")
        print("  changes  share  TLACC's share  reward - TLACC's (same episode)")
        for k in range(5):
            label = "4+" if k == 4 else str(k)
            mean = sum(diff[k]) / len(diff[k]) if diff[k] else float("nan")
            print(f"  {label:>7}  {share[k] / n:5.3f}  {t_share[k] / len(tlacc):13.3f}  {mean:+.2f}")
        print("  who changed lanes      share  reward - TLACC's  its sum an episode")
        for key, name in [((True, False), "it alone"), ((False, True), "TLACC alone"),
                          ((True, True), "both"), ((False, False), "neither")]:
            v = cross[key]
            mean = sum(v) / len(v) if v else float("nan")
            print(f"  {name:<20}  {len(v) / n:5.3f}  {mean:+16.2f}  {sum(v) / n:+18.2f}")
        print("  where both changed, by its changes and TLACC's (3: 3 or more)")
        print("  it  TLACC  share  reward - TLACC's  its sum an episode")
        for (a, b), v in sorted(pairs.items()):
            print(f"  {a:>2}  {b:>5}  {len(v) / n:5.3f}  {sum(v) / len(v):+16.2f}  {sum(v) / n:+18.2f}")
        changed = (len(cross[(True, False)]) + len(cross[(True, True)])) / n
        t_changed = sum(int(r["lane_changes"]) > 0 for r in tlacc.values()) / len(tlacc)
        print(f"  one change in each episode it changed lanes in: {changed:.2f} an episode "
              f"(TLACC changes lanes in {t_changed:.2f} of the episodes)")


if __name__ == "__main__":
    main()
