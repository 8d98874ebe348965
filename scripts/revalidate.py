#!/usr/bin/env python3
"""PASAC checkpoints validated on many validation episodes, paired with TLACC (issue 27, round 8).

Rounds 1-7 validated on 30 episodes, where one rare episode moves a mean by up to 43. This runs
`compare` on N validation episodes (base seed 777, 0.11 veh/s, i = 0..N-1, so the first 30 are
the earlier rounds') for each checkpoint and keeps its episodes as a small CSV,
`<out>/<tag>.csv` (the tag: the run folder's name, as in `results/tuning/`), beside TLACC's on
the same episodes (`<out>/tlacc.csv`, made first if missing):

    python3 scripts/revalidate.py --out results/tuning/v200 /tmp/tuning/t51-t49-hold6__seed10[123]__100k

A run folder is `scripts/tuning-trial.sh`'s (its checkpoint `train/final.pasac`); a `.pasac`
file is taken as it is, tagged `--tag` (one file) or `<run>__<file stem>` (`<run>/train/` or
`<run>/` holding it); an ensemble's `.toml` manifest (round 19) is tagged `--tag` or its stem. `--seed 888` validates on the selection set of rounds 7-8 instead;
`--density 0.05` or `0.20` at another flow (round 12: the gate is at every density). Then

    python3 scripts/revalidate.py --summary results/tuning/v200

prints one line a run (mean, paired difference against TLACC with its 95% interval over
episodes, lane changes, the 4 worst episodes' share of what the lost episodes lose, the worst
episode), one a config (the mean over its seeds, each seed's mean one sample) and, for base seed
777, rounds 1-7's configs ranked here beside their 30-episode means (Spearman's rank correlation).
`--summary FOLDER --split TAG` splits one run against TLACC by reward term, over all episodes
and by which of the two changed lanes (round 13). Build `compare` first: `cargo build --release
--example compare`.
"""

import argparse
import csv
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
from collections import defaultdict

from tuning_table import TERMS  # the six reward terms, in results.json's order

FIELDS = ["seed", "total_reward", *TERMS, "avg_speed", "lane_changes", "jerk_rms",
          "cap_interventions", "collided"]
# Two-sided 95% Student t quantiles by degrees of freedom; between two entries the lower one's
# (wider) is taken, beyond the last the normal's.
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262,
       10: 2.228, 12: 2.179, 15: 2.131, 20: 2.086, 30: 2.042, 60: 2.000, 120: 1.980, 1000: 1.962}


def t95(df):
    if df > 1000:
        return 1.960
    return T95[max(k for k in T95 if k <= df)]


ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Configs from this one on were chosen on many episodes; the ranking against the first 30 is
# of the earlier ones (rounds 1-7), which were chosen on 30.
FIRST_CHOSEN_ON_MANY = 67
# Rounds 1-11 validated at this density alone.
DEFAULT_DENSITY = 0.11


def run_compare(compare, controller, checkpoint, episodes, seed, density):
    args = [compare, "--controllers", controller, "--densities", str(density), "--episodes",
            str(episodes), "--seed", str(seed), "--collision-episodes", "0", "--overwrite"]
    if checkpoint:
        args += ["--checkpoint", f"pasac-val={checkpoint}"]
    with tempfile.TemporaryDirectory() as tmp:
        done = subprocess.run(args + ["--out", tmp], stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True)
        if done.returncode != 0:
            raise SystemExit(f"{' '.join(args)} failed ({done.returncode}):\n{done.stderr}")
        with open(os.path.join(tmp, "results.json"), encoding="utf-8") as f:
            res = json.load(f)
    prefix = "pasac" if checkpoint else controller
    eps = [e for e in res["episodes"] if e["controller"].startswith(prefix)]
    if len(eps) != episodes:
        raise SystemExit(f"{checkpoint or controller}: {len(eps)} episodes, not {episodes}")
    return eps


def write_csv(path, eps):
    with open(path, "w", encoding="utf-8", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(FIELDS)
        for e in eps:
            row = [e["seed"], f"{e['total_reward']:.4f}"]
            row += [f"{e['reward_terms'][t]:.4f}" for t in TERMS]
            row += [f"{e['avg_speed']:.4f}", e["lane_changes"], f"{e['jerk_rms']:.4f}",
                    e["cap_interventions"], int(e["collided"])]
            w.writerow(row)


def read_csv(path):
    with open(path, encoding="utf-8") as f:
        return {int(r["seed"]): r for r in csv.DictReader(f)}


def checkpoint_of(run, tag):
    if run.endswith(".toml"):
        # An ensemble's manifest (round 19): tagged by --tag or its file's stem.
        return run, tag or os.path.basename(run)[: -len(".toml")]
    if run.endswith(".pasac"):
        if tag:
            return run, tag
        # .../<run>/train/checkpoint_50000.pasac: "<run>__checkpoint_50000".
        folder, name = os.path.split(os.path.abspath(run))
        if os.path.basename(folder) == "train":
            folder = os.path.dirname(folder)
        return run, f"{os.path.basename(folder)}__{name[: -len('.pasac')]}"
    if tag:
        raise SystemExit(f"{run}: --tag names a lone .pasac file; "
                         "a run folder is tagged by its name")
    # An ensemble's run (`members` > 1, round 20) leaves the manifest final.toml.
    policy = os.path.join(run, "train", "final.toml")
    if not os.path.exists(policy):
        policy = os.path.join(run, "train", "final.pasac")
    return policy, os.path.basename(run.rstrip("/"))


def read_settings(folder):
    """A folder's validation set; folders written before `--density` hold 0.11 veh/s."""
    with open(os.path.join(folder, "settings.json"), encoding="utf-8") as f:
        return {"density": DEFAULT_DENSITY, **json.load(f)}


def folder_settings(out, episodes, seed, density):
    """The folder's validation set, written with its first run and checked on every later one,
    so that every CSV of a folder holds the same episodes as its `tlacc.csv`."""
    path = os.path.join(out, "settings.json")
    want = {"episodes": episodes, "seed": seed, "density": density}
    if os.path.exists(path):
        have = read_settings(out)
        if have != want:
            raise SystemExit(f"{out} holds validation runs of {have}, not {want}")
    else:
        with open(path, "w", encoding="utf-8") as f:
            json.dump(want, f)
            f.write("\n")


def validate(args):
    if args.tag and len(args.runs) > 1:
        raise SystemExit("--tag names one checkpoint; give one .pasac file with it")
    if not os.path.exists(args.compare):
        raise SystemExit(f"no compare binary at {args.compare}: "
                         "cargo build --release --example compare")
    os.makedirs(args.out, exist_ok=True)
    folder_settings(args.out, args.episodes, args.seed, args.density)
    base = os.path.join(args.out, "tlacc.csv")
    if not os.path.exists(base):
        write_csv(base, run_compare(args.compare, "tlacc", None, args.episodes, args.seed,
                                         args.density))
    for run in args.runs:
        checkpoint, tag = checkpoint_of(run, args.tag)
        if not os.path.exists(checkpoint):
            raise SystemExit(f"{run}: no checkpoint at {checkpoint}")
        eps = run_compare(args.compare, "pasac", checkpoint, args.episodes, args.seed,
                          args.density)
        write_csv(os.path.join(args.out, f"{tag}.csv"), eps)
        print(f"{tag}: {statistics.fmean(e['total_reward'] for e in eps):.2f}", flush=True)


def split_tag(tag):
    """`<config>__seed<S>__<steps>[__<checkpoint>]` as (config, seed, steps, checkpoint)."""
    parts = tag.split("__") + ["", "", ""]
    return parts[0], parts[1], parts[2], "__".join(p for p in parts[3:] if p)


def summary(folder):
    base = read_csv(os.path.join(folder, "tlacc.csv"))
    tl = statistics.fmean(float(r["total_reward"]) for r in base.values())
    settings = read_settings(folder)
    print(f"tlacc: {tl:.2f} over {len(base)} episodes (base seed {settings['seed']}, "
          f"{settings['density']} veh/s)\n")
    # worst4_share: the 4 worst episodes' share of every episode's loss to TLACC (the episodes
    # where PASAC does better left out).
    # jerky_episodes: jerk RMS above 1.5 m/s³ (issue 11's mark); quiet_jerk_rms: the mean jerk
    # RMS of the episodes with no lane change and no leader-gap cost (free driving).
    print("run,episodes,reward,paired_diff,paired_ci95,lane_changes_per_ep,worst4_share,"
          "worst_episode,worst_diff,jerky_episodes,quiet_jerk_rms")
    by_config = defaultdict(list)
    for name in sorted(os.listdir(folder)):
        if not name.endswith(".csv") or name == "tlacc.csv":
            continue
        run = read_csv(os.path.join(folder, name))
        if set(run) != set(base):
            raise SystemExit(f"{name}: not the episodes of tlacc.csv")
        diffs = sorted((float(r["total_reward"]) - float(base[s]["total_reward"]), s)
                       for s, r in run.items())
        d = [x for x, _ in diffs]
        n = len(d)
        mean = statistics.fmean(float(r["total_reward"]) for r in run.values())
        half = t95(n - 1) * statistics.stdev(d) / math.sqrt(n) if n > 1 else float("nan")
        lost = sum(x for x in d if x < 0)
        share = sum(min(x, 0.0) for x in d[:4]) / lost if lost < 0 else float("nan")
        changes = statistics.fmean(int(r["lane_changes"]) for r in run.values())
        tag = name[: -len(".csv")]
        jerky = sum(float(r["jerk_rms"]) > 1.5 for r in run.values())
        quiet = [float(r["jerk_rms"]) for r in run.values()
                 if int(r["lane_changes"]) == 0 and float(r["leader_gap"]) == 0.0]
        quiet_jerk = f"{statistics.fmean(quiet):.2f}" if quiet else "nan"
        print(f"{tag},{n},{mean:.2f},{sum(d) / n:.2f},{half:.2f},{changes:.2f},{share:.2f},"
              f"{diffs[0][1]},{diffs[0][0]:.1f},{jerky},{quiet_jerk}")
        config, seed, steps, checkpoint = split_tag(tag)
        by_config[(config, steps, checkpoint)].append((seed, tag, mean))
    print("\nconfig,steps,checkpoint,seeds,mean_over_seeds,ci95_over_seeds,seed_means")
    for (config, steps, checkpoint), runs in sorted(
            by_config.items(), key=lambda kv: -statistics.fmean(m for _, _, m in kv[1])):
        means = [m for _, _, m in runs]
        k = len(means)
        half = t95(k - 1) * statistics.stdev(means) / math.sqrt(k) if k > 1 else float("nan")
        seeds = " ".join(s.removeprefix("seed") or "?" for s, _, _ in runs)
        print(f"{config},{steps},{checkpoint},{seeds},{statistics.fmean(means):.2f},{half:.2f},"
              + " ".join(f"{m:.1f}" for m in means))
    if settings["seed"] == 777 and settings["density"] == DEFAULT_DENSITY:
        against_30(by_config)


def split(folder, tag):
    """One run against TLACC by reward term: over all the folder's episodes, then by which of the
    two changed lanes in the episode, each group's sum divided by the number of episodes (so the
    groups add up to the whole)."""
    base = read_csv(os.path.join(folder, "tlacc.csv"))
    run = read_csv(os.path.join(folder, f"{tag}.csv"))
    if set(run) != set(base):
        raise SystemExit(f"{tag}: not the episodes of tlacc.csv")
    n = len(base)
    groups = {"all episodes": list(run)}
    for mine, theirs, name in [(1, 0, "PASAC changes, TLACC not"), (1, 1, "both change"),
                               (0, 0, "neither changes"), (0, 1, "TLACC changes, PASAC not")]:
        groups[name] = [s for s in run if (int(run[s]["lane_changes"]) > 0) == bool(mine)
                        and (int(base[s]["lane_changes"]) > 0) == bool(theirs)]
    print(f"{tag} against TLACC, per episode over {n} (PASAC - TLACC; positive is better)")
    print("group,episodes,total," + ",".join(TERMS))
    for name, seeds in groups.items():
        diff = [sum(float(run[s][t]) - float(base[s][t]) for s in seeds) / n
                for t in ["total_reward", *TERMS]]
        print(f"{name},{len(seeds)}," + ",".join(f"{d:+.2f}" for d in diff))


def mean_30(tag):
    """A run's mean over rounds 1-7's 30 validation episodes (results/tuning/<tag>.json)."""
    path = os.path.join(ROOT, "results", "tuning", f"{tag}.json")
    if not os.path.exists(path):
        return None
    with open(path, encoding="utf-8") as f:
        eps = [e for e in json.load(f)["episodes"] if e["controller"].startswith("pasac")]
    return statistics.fmean(e["total_reward"] for e in eps)


def average_ranks(xs):
    order = sorted(range(len(xs)), key=lambda i: xs[i])
    r = [0.0] * len(xs)
    k = 0
    while k < len(order):
        j = k
        while j + 1 < len(order) and xs[order[j + 1]] == xs[order[k]]:
            j += 1
        for m in range(k, j + 1):
            r[order[m]] = (k + j) / 2
        k = j + 1
    return r


def spearman(a, b):
    """Spearman's rank correlation: Pearson's on the ranks, ties given their average rank."""
    ra, rb = average_ranks(a), average_ranks(b)
    ma, mb = statistics.fmean(ra), statistics.fmean(rb)
    cov = sum((x - ma) * (y - mb) for x, y in zip(ra, rb))
    return cov / math.sqrt(sum((x - ma) ** 2 for x in ra) * sum((y - mb) ** 2 for y in rb))


def against_30(by_config):
    """Rounds 1-7's configs run on tuning seeds 101-103, ranked by the mean over those seeds on
    this folder's episodes and on the first 30 (the validation that chose them)."""
    rows = []
    for (config, steps, checkpoint), runs in by_config.items():
        number = config[1:].split("-")[0]
        if checkpoint or not number.isdigit() or int(number) >= FIRST_CHOSEN_ON_MANY:
            continue
        chosen = {seed: (tag, mean) for seed, tag, mean in runs
                  if seed in ("seed101", "seed102", "seed103")}
        if len(chosen) < 3:
            continue
        few = [mean_30(tag) for tag, _ in chosen.values()]
        if None not in few:
            many = statistics.fmean(m for _, m in chosen.values())
            rows.append((config, steps, many, statistics.fmean(few)))
    if len(rows) < 3:
        print("\n(fewer than 3 configs of rounds 1-7 on seeds 101-103 with their 30-episode runs "
              "in results/tuning/: no ranking against the first 30)")
        return
    rows.sort(key=lambda r: -r[2])
    print(f"\nrounds 1-7's configs on seeds 101-103 ({len(rows)}): the mean here beside the mean "
          "on the first 30 validation episodes, which chose them")
    print("config,steps,mean_here,mean_30")
    for config, steps, many, few in rows:
        print(f"{config},{steps},{many:.2f},{few:.2f}")
    rho = spearman([r[2] for r in rows], [r[3] for r in rows])
    print(f"Spearman rank correlation of the two orders over {len(rows)} configs: {rho:.2f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="*",
                    help="tuning-trial run folders, .pasac checkpoints or ensemble .toml manifests")
    ap.add_argument("--out", default="results/tuning/v200", help="where the episode CSVs go")
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--seed", type=int, default=777, help="the validation base seed")
    ap.add_argument("--density", type=float, default=DEFAULT_DENSITY,
                    help="the validation traffic's flow, veh/s (one a folder)")
    ap.add_argument("--tag", help="the tag of a lone .pasac checkpoint")
    ap.add_argument("--compare",
                    default=os.path.join(ROOT, "target", "release", "examples", "compare"),
                    help="the compare binary (default: the workspace's release build)")
    ap.add_argument("--summary", metavar="FOLDER", help="print the table of a folder of CSVs")
    ap.add_argument("--split", metavar="TAG",
                    help="with --summary: one run against TLACC by term and by who changed lanes")
    args = ap.parse_args()
    if args.split and not args.summary:
        ap.error("--split reads the folder given by --summary")
    if args.split:
        split(args.summary, args.split)
    elif args.summary:
        summary(args.summary)
    elif args.runs:
        validate(args)
    else:
        ap.error("give run folders to validate, or --summary FOLDER")


if __name__ == "__main__":
    sys.exit(main())
