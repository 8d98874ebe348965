#!/usr/bin/env python3
"""Where a validation run loses to TLACC, episode by episode (issue 27, round 4).

Pairs each PASAC validation run (`results/tuning/<config>__seed<S>__<steps>.json`, see
`scripts/tuning_table.py`) with TLACC on the same 30 validation episodes,
`results/tuning/baseline/tlacc-validation.json`, made by

    cargo run --release --example compare -- --controllers tlacc --densities 0.11 --episodes 30 \
        --seed 777 --collision-episodes 0 --out /tmp/val-tlacc

and splits the mean loss (PASAC - TLACC, per episode) into two parts:

- the tail: the share of the loss in the run's 4 worst episodes (of 30);
- the quiet episodes: those where neither controller pays any leader-gap cost and both make the
  same number of lane changes, at most one; the median of PASAC's speed term minus TLACC's there
  is what the learner loses just driving along.

    python3 scripts/loss_split.py results/tuning/t27*.json

With `--episode SEED` it prints instead, for every run, that validation episode's reward terms
beside TLACC's (how often one traffic seed recurs among the worst):

    python3 scripts/loss_split.py --episode 1876621633240 results/tuning/t*.json
"""

import argparse
import json
import os
import statistics

from tuning_table import TERMS  # the six reward terms, in results.json's order

TAIL = 4


def episodes(path, controller_prefix):
    with open(path, encoding="utf-8") as f:
        res = json.load(f)
    return {
        e["seed"]: e
        for e in res["episodes"]
        if e["density"] == 0.11 and e["controller"].startswith(controller_prefix)
    }


def split(run, base):
    missing = set(run) - set(base)
    if missing:
        raise SystemExit(f"{len(missing)} episodes have no TLACC episode on the same seed")
    diffs = sorted(run[s]["total_reward"] - base[s]["total_reward"] for s in run)
    loss = sum(diffs) / len(diffs)
    tail = sum(diffs[:TAIL]) / len(diffs)
    quiet = [
        run[s]["reward_terms"]["speed"] - base[s]["reward_terms"]["speed"]
        for s in run
        if run[s]["lane_changes"] == base[s]["lane_changes"] <= 1
        and run[s]["reward_terms"]["leader_gap"] == 0.0
        and base[s]["reward_terms"]["leader_gap"] == 0.0
    ]
    return loss, tail, quiet


def print_episode(seed, paths, base):
    if seed not in base:
        raise SystemExit(f"episode {seed} is not among TLACC's validation episodes")
    print("run,total_reward," + ",".join(TERMS))
    rows = [("tlacc", base[seed])]
    for path in paths:
        run = episodes(path, "pasac")
        if seed in run:
            rows.append((os.path.basename(path)[: -len(".json")], run[seed]))
    for name, e in rows:
        terms = ",".join(f"{e['reward_terms'][t]:.1f}" for t in TERMS)
        print(f"{name},{e['total_reward']:.1f},{terms}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", help="validation results.json files of PASAC runs")
    ap.add_argument(
        "--baseline",
        default="results/tuning/baseline/tlacc-validation.json",
        help="TLACC on the same validation episodes",
    )
    ap.add_argument("--episode", type=int, help="print this episode's terms for every run")
    args = ap.parse_args()
    base = episodes(args.baseline, "tlacc")
    if args.episode is not None:
        print_episode(args.episode, args.runs, base)
        return
    print("run,episodes,loss_vs_tlacc,worst4_loss,worst4_share,quiet_episodes,quiet_median_speed_loss")
    for path in args.runs:
        run = episodes(path, "pasac")
        if not run:
            continue
        loss, tail, quiet = split(run, base)
        share = tail / loss if loss < 0 else float("nan")
        median = statistics.median(quiet) if quiet else float("nan")
        name = os.path.basename(path)[: -len(".json")]
        print(f"{name},{len(run)},{loss:.1f},{tail:.1f},{share:.2f},{len(quiet)},{median:.1f}")


if __name__ == "__main__":
    main()
