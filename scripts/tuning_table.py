#!/usr/bin/env python3
"""The PASAC tuning table (issue 27), `results/pasac-tuning.csv`, from the validation runs.

Each validation run is a `results.json` written by
`cargo run --release --example compare -- --controllers pasac --densities 0.11 --episodes 30
--seed 777 --collision-episodes 0 --checkpoint pasac-<tag>=<checkpoint>` and committed as
`results/tuning/<config>__seed<S>__<steps>.json`, where <config> names `configs/tuning/<config>.toml`.
Every PASAC row of every file gives one line: the validation reward, the six reward terms, the
mean speed, lane changes per episode, jerk RMS and collisions, and (from round 8 on) the same
checkpoint's mean on 200 validation episodes where `scripts/revalidate.py` ran it.

    python3 scripts/tuning_table.py results/tuning/*.json > results/pasac-tuning.csv
"""

import csv
import json
import os
import sys

TERMS = ["leader_gap", "follower_gap", "speed", "jerk", "lane_change", "collision"]


def rows(path):
    config, seed, steps = os.path.basename(path)[: -len(".json")].split("__")
    with open(path, encoding="utf-8") as f:
        res = json.load(f)
    eps = [e for e in res["episodes"] if e["controller"].startswith("pasac")]
    n = len(eps)
    if n == 0:
        return
    mean = lambda xs: sum(xs) / n
    out = {
        "config": config,
        "seeds": seed.removeprefix("seed"),
        "steps": steps,
        "episodes": n,
        "validation_reward": f"{mean(e['total_reward'] for e in eps):.2f}",
    }
    for t in TERMS:
        out[f"{t}_term"] = f"{mean(e['reward_terms'][t] for e in eps):.2f}"
    out["avg_speed"] = f"{mean(e['avg_speed'] for e in eps):.2f}"
    out["lane_changes_per_ep"] = f"{mean(e['lane_changes'] for e in eps):.2f}"
    out["jerk_rms"] = f"{mean(e['jerk_rms'] for e in eps):.2f}"
    out["collisions"] = sum(e["collided"] for e in eps)
    out["validation_reward_200ep"] = reward_200(path)
    yield out


def reward_200(json_path):
    """The same checkpoint's mean on 200 validation episodes (round 8 on), where it was run:
    `v200/<tag>.csv` beside its `<tag>.json`, written by `scripts/revalidate.py`; empty
    otherwise."""
    tag = os.path.basename(json_path)[: -len(".json")]
    path = os.path.join(os.path.dirname(json_path), "v200", f"{tag}.csv")
    if not os.path.exists(path):
        return ""
    with open(path, encoding="utf-8") as f:
        rewards = [float(r["total_reward"]) for r in csv.DictReader(f)]
    return f"{sum(rewards) / len(rewards):.2f}"


def main(paths):
    w = None
    for p in sorted(paths):
        for r in rows(p):
            if w is None:
                w = csv.DictWriter(sys.stdout, fieldnames=list(r), lineterminator="\n")
                w.writeheader()
            w.writerow(r)


if __name__ == "__main__":
    main(sys.argv[1:])
