#!/usr/bin/env bash
# Round 20 (issue 27), one tuning seed: t85's ensemble (three learners on one stream, the median)
# at three flows, t86's (the same members on their mean: t85's manifest with accel = "mean") at
# three flows, and each member alone at 0.11, on 200 validation episodes each. First:
#   scripts/tuning-trial.sh t85-t68-members3 101 100000
#   scripts/round20-validate.sh 101
# COMPARE=path/to/compare overrides the workspace's release build.
set -euo pipefail
cd "$(dirname "$0")/.."
s=$1
work=${TUNING_WORK:-/tmp/tuning}
run=$work/t85-t68-members3__seed${s}__100k
m86=$work/t86-t85-mean__seed${s}__100k/train
mkdir -p "$m86"
sed -e 's/^accel = "median"/accel = "mean"/' -e "s#\"member#\"$run/train/member#g" \
  "$run/train/final.toml" > "$m86/final.toml"
C=--compare=${COMPARE:-target/release/examples/compare}
for d in 0.11 0.05 0.20; do
  case $d in 0.11) out=results/tuning/v200;; *) out=results/tuning/v200-d$d;; esac
  python3 scripts/revalidate.py "$C" --density $d --out $out "$run" "$work/t86-t85-mean__seed${s}__100k"
done
for k in 0 1 2; do
  python3 scripts/revalidate.py "$C" --out results/tuning/v200 \
    --tag "t85-t68-members3__seed${s}__100k__member$k" "$run/train/member$k/final.pasac"
done
