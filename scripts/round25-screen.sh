#!/usr/bin/env bash
# Round 25 (issue 27): t93, t94 and t95 (the learner over the MPC's acceleration) trained on ten tuning
# seeds, 101-110, two runs at a time, then each run validated on the 200 validation episodes
# (base seed 777) at each of the three flows, and the ACC row and the rule-based changer on the
# same episodes for what the learner adds to the MPC. Ten seeds, not five: round 24 showed five
# too few to tell a config's gain from its seeds' luck.
#   scripts/round25-screen.sh                        # all three, about 50 minutes on 2 cores
#   scripts/round25-screen.sh t95-t94-dead-zone      # one (t95 was added after t93 and t94 ran)
# TRIAL=path/to/tuning-trial.sh and COMPARE=path/to/compare override the workspace's scripts.
set -euo pipefail
cd "$(dirname "$0")/.."
seeds=(101 102 103 104 105 106 107 108 109 110)
configs=("$@")
[[ ${#configs[@]} -gt 0 ]] || configs=(t93-t68-mpc-residual t94-t93-residual0.1 t95-t94-dead-zone)
trial=${TRIAL:-scripts/tuning-trial.sh}
for c in "${configs[@]}"; do
  for s in "${seeds[@]}"; do echo "$c $s"; done
done | xargs -P 2 -L 1 bash -c "$trial \$0 \$1 100000"
for c in "${configs[@]}"; do
  COMPARE=${COMPARE:-target/release/examples/compare} scripts/round22-validate.sh "$c" "${seeds[@]}"
done
C=${COMPARE:-target/release/examples/compare}
for d in 0.11 0.05 0.20; do
  "$C" --controllers acc,rule --densities $d --episodes 200 --seed 777 --collision-episodes 0 \
    --out "${TUNING_WORK:-/tmp/tuning}/round25-baselines-d$d" --overwrite | grep -E "^\| *0\." || true
done
