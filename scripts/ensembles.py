#!/usr/bin/env python3
"""Ensemble manifests over tuning runs (issue 27, round 19): one `.toml` a subset of the runs.

Every `--size`-subset of the given `scripts/tuning-trial.sh` run folders becomes one ensemble
(`lanechange_eval::ensemble`: the members' median or mean command, the majority lane decision),
written to `<out>/ens<size>-<config>-<combine>__seed<S1>-<S2>-...__<steps>.toml` with absolute
member paths, so that `scripts/revalidate.py` tags it like a run and `--summary` groups the
subsets of one config as the seeds of one row:

    python3 scripts/ensembles.py --size 3 --out /tmp/ens /tmp/tuning/t68-t51-actor-average__seed10[1-5]__100k
    python3 scripts/revalidate.py --out results/tuning/v200 /tmp/ens/*.toml

`--checkpoint checkpoint_30000.pasac` takes each run's checkpoint of that name (in `<run>/train/`)
instead of `final.pasac`, and tags the steps by it (`30k`).
"""

import argparse
import itertools
import os
import re


def run_parts(run):
    """`<config>__seed<S>__<steps>` of a tuning-trial run folder."""
    name = os.path.basename(run.rstrip("/"))
    m = re.fullmatch(r"(.+)__seed(\d+)__(\w+)", name)
    if not m:
        raise SystemExit(f"{run}: not a tuning-trial run folder (<config>__seed<S>__<steps>)")
    return m.group(1), m.group(2), m.group(3)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="tuning-trial run folders of one config")
    ap.add_argument("--size", type=int, default=3, help="members an ensemble")
    ap.add_argument("--combine", choices=["median", "mean"], default="median")
    ap.add_argument("--checkpoint", default="final.pasac",
                    help="each member's checkpoint in <run>/train/")
    ap.add_argument("--out", required=True, help="folder for the manifests")
    args = ap.parse_args()
    parts = [run_parts(r) for r in args.runs]
    configs = {c for c, _, _ in parts}
    if len(configs) != 1:
        raise SystemExit(f"the runs are of {len(configs)} configs ({sorted(configs)}), not one")
    if not 1 <= args.size <= len(args.runs):
        raise SystemExit(f"--size {args.size}: between 1 and the {len(args.runs)} runs given")
    config = configs.pop()
    steps = parts[0][2]
    m = re.fullmatch(r"checkpoint_(\d+)000\.pasac", args.checkpoint)
    if m:
        steps = f"{m.group(1)}k"
    os.makedirs(args.out, exist_ok=True)
    runs = sorted(zip(args.runs, parts), key=lambda rp: int(rp[1][1]))
    for subset in itertools.combinations(runs, args.size):
        members = []
        for run, _ in subset:
            path = os.path.abspath(os.path.join(run, "train", args.checkpoint))
            if not os.path.isfile(path):
                raise SystemExit(f"{path}: no such checkpoint")
            members.append(path)
        seeds = "-".join(p[1] for _, p in subset)
        tag = f"ens{args.size}-{config}-{args.combine}__seed{seeds}__{steps}"
        with open(os.path.join(args.out, f"{tag}.toml"), "w", encoding="utf-8") as f:
            f.write(f"# {tag}: scripts/ensembles.py\n")
            f.write("members = [\n" + "".join(f'    "{p}",\n' for p in members) + "]\n")
            f.write(f'accel = "{args.combine}"\n')
        print(tag)


if __name__ == "__main__":
    main()
