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

`--snapshots K --name CONFIG` (round 21) instead writes one manifest a run, over its own last K
policies (`final.pasac` and the K - 1 checkpoints before it, `--every` decisions apart): the
manifest `TrainConfig::snapshots = K` writes as `final.toml`, tagged `<CONFIG>__seed<S>__<steps>`
as that config's run:

    python3 scripts/ensembles.py --snapshots 3 --name t87-t68-snapshots3 --out /tmp/ens /tmp/tuning/t68-t51-actor-average__seed10[1-5]__100k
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


def write(path, tag, members, combine):
    with open(path, "w", encoding="utf-8") as f:
        f.write(f"# {tag}: scripts/ensembles.py\n")
        f.write("members = [\n" + "".join(f'    "{p}",\n' for p in members) + "]\n")
        f.write(f'accel = "{combine}"\n')
    print(tag)


def snapshots(args):
    """One manifest a run over its last `--snapshots` policies."""
    os.makedirs(args.out, exist_ok=True)
    for run in args.runs:
        _, seed, steps = run_parts(run)
        m = re.fullmatch(r"(\d+)k", steps)
        if not m:
            raise SystemExit(f"{run}: steps {steps!r} not in thousands")
        total = int(m.group(1)) * 1000
        names = [f"checkpoint_{total - i * args.every}.pasac" for i in range(args.snapshots - 1, 0, -1)]
        members = []
        for name in names + ["final.pasac"]:
            path = os.path.abspath(os.path.join(run, "train", name))
            if not os.path.isfile(path):
                raise SystemExit(f"{path}: no such checkpoint")
            members.append(path)
        tag = f"{args.name}__seed{seed}__{steps}"
        write(os.path.join(args.out, f"{tag}.toml"), tag, members, args.combine)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="tuning-trial run folders of one config")
    ap.add_argument("--size", type=int, default=3, help="members an ensemble")
    ap.add_argument("--combine", choices=["median", "mean"], default="median")
    ap.add_argument("--checkpoint", default="final.pasac",
                    help="each member's checkpoint in <run>/train/")
    ap.add_argument("--out", required=True, help="folder for the manifests")
    ap.add_argument("--snapshots", type=int, default=0,
                    help="one manifest a run over its last K policies (with --name)")
    ap.add_argument("--every", type=int, default=10000, help="decisions between snapshots")
    ap.add_argument("--name", help="the config the snapshot manifests are tagged as")
    args = ap.parse_args()
    if args.snapshots:
        if args.snapshots < 2 or not args.name:
            raise SystemExit("--snapshots K needs K >= 2 and --name CONFIG")
        return snapshots(args)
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
        write(os.path.join(args.out, f"{tag}.toml"), tag, members, args.combine)


if __name__ == "__main__":
    main()
