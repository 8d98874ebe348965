#!/usr/bin/env bash
# Round 22 (issue 27): a config's tuning runs validated at three flows (200 episodes each). First
# train them (a seed at a time, or two beside each other):
#   scripts/tuning-trial.sh t92-t91-three-updates 102 100000
#   scripts/round22-validate.sh t92-t91-three-updates 102 103
# COMPARE=path/to/compare overrides the workspace's release build.
set -euo pipefail
cd "$(dirname "$0")/.."
config=$1; shift
runs=()
for s in "$@"; do runs+=("${TUNING_WORK:-/tmp/tuning}/${config}__seed${s}__100k"); done
C=--compare=${COMPARE:-target/release/examples/compare}
for d in 0.11 0.05 0.20; do
  case $d in 0.11) out=results/tuning/v200;; *) out=results/tuning/v200-d$d;; esac
  python3 scripts/revalidate.py $C --density $d --out $out "${runs[@]}"
done
