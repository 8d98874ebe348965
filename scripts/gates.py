#!/usr/bin/env python3
"""Per-controller (and per-checkpoint) behaviour of a `compare` run, as Markdown tables.

Reads a `results.json` written by `cargo run --release --example compare` and prints, for each
density, one row per controller and PASAC checkpoint: episodes, collisions, mean speed, lane
changes (total, per episode, most in one episode), episodes with two changes within 3 s, the pass
rate over the initial leader, RMS jerk (mean, max, episodes above 1.5 m/s^3), the share of steps on
which the safe-speed cap changed the command, and the mean reward. results/README.md quotes it:

    python3 scripts/gates.py results/typical-start/results.json
    python3 scripts/gates.py results/results.json
"""

import json
import sys
from collections import defaultdict


def main(path: str) -> None:
    with open(path, encoding="utf-8") as f:
        results = json.load(f)
    groups = defaultdict(list)
    for e in results["episodes"]:
        groups[(e["density"], e["controller"], e.get("checkpoint") or "")].append(e)
    print(
        "| density | controller | episodes | collisions | speed (m/s) | lane changes | per ep. | max in ep. "
        "| ep. with 2 within 3 s | passed leader | jerk RMS mean / max | ep. jerk RMS > 1.5 | cap steps | reward |"
    )
    print("|" + "---|" * 14)
    order = {"pasac": 0, "tlacc": 1, "acc": 2, "rule": 3}
    for (density, ctrl, ckpt), eps in sorted(
        groups.items(), key=lambda kv: (kv[0][0] != 0.11, kv[0][0], order.get(kv[0][1].split("-")[0], 9), kv[0][2])
    ):
        n = len(eps)
        name = {"tlacc": "MPC", "acc": "ACC", "rule": "rule-based"}.get(ctrl, ctrl)
        if ctrl.startswith("pasac"):
            name = "PASAC" + ctrl[len("pasac"):]
        if ckpt:
            name += " " + ckpt.split("/")[-2]
        changes = sum(e["lane_changes"] for e in eps)
        close = sum(
            1
            for e in eps
            if e["min_lane_change_interval_s"] is not None and e["min_lane_change_interval_s"] < 3.0 - 1e-9
        )
        led = [e for e in eps if e["passed_leader"] is not None]
        passed = sum(1 for e in led if e["passed_leader"])
        jerk = [e["jerk_rms"] for e in eps]
        caps = sum(e["cap_interventions"] for e in eps) / max(1, sum(e["steps"] for e in eps))
        print(
            f"| {density:.2f} | {name} | {n} | {sum(e['collided'] for e in eps)} "
            f"| {sum(e['avg_speed'] for e in eps) / n:.2f} | {changes} | {changes / n:.2f} "
            f"| {max(e['lane_changes'] for e in eps)} | {close} "
            f"| {passed}/{len(led)} ({100 * passed / max(1, len(led)):.0f}%) "
            f"| {sum(jerk) / n:.2f} / {max(jerk):.2f} | {sum(1 for j in jerk if j > 1.5)} "
            f"| {100 * caps:.2f}% | {sum(e['total_reward'] for e in eps) / n:.2f} |"
        )


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/results.json")
