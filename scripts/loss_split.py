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

With `--results FILE --row NAME` it splits instead a row of a `compare` run against TLACC in the
same file, per density, each traffic seed's difference averaged over the row's checkpoints (its
training seeds): the mean, the median, the share of the lost total in the 5 and 10 worst traffic
seeds, and how many the row wins:

    python3 scripts/loss_split.py --results results/tuned-round8/results.json --row pasac-tuned-r8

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


def split_row(path, row):
    with open(path, encoding="utf-8") as f:
        res = json.load(f)
    mpc = {(e["density"], e["seed"]): e["total_reward"]
           for e in res["episodes"] if e["controller"] == "tlacc"}
    by = {}
    for e in res["episodes"]:
        if e["controller"] == row:
            by.setdefault(e["density"], {}).setdefault(e["seed"], []).append(
                e["total_reward"] - mpc[(e["density"], e["seed"])])
    if not by:
        raise SystemExit(f"{path}: no episodes of the row {row}")
    print("density,traffic_seeds,mean_diff,median_diff,worst5_share,worst10_share,wins")
    for density in sorted(by):
        d = sorted(statistics.fmean(v) for v in by[density].values())
        lost = sum(x for x in d if x < 0)
        share = lambda k: sum(min(x, 0.0) for x in d[:k]) / lost if lost < 0 else float("nan")
        print(f"{density},{len(d)},{statistics.fmean(d):.2f},{statistics.median(d):.2f},"
              f"{share(5):.2f},{share(10):.2f},{sum(x > 0 for x in d)}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="*", help="validation results.json files of PASAC runs")
    ap.add_argument(
        "--baseline",
        default="results/tuning/baseline/tlacc-validation.json",
        help="TLACC on the same validation episodes",
    )
    ap.add_argument("--episode", type=int, help="print this episode's terms for every run")
    ap.add_argument("--results", help="a compare results.json holding the row and TLACC")
    ap.add_argument("--row", help="the row of --results to split against TLACC")
    args = ap.parse_args()
    if args.results:
        if not args.row:
            ap.error("--results needs --row")
        split_row(args.results, args.row)
        return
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
