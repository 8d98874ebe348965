#!/usr/bin/env bash
# The `pasac-tuned-r25` row (issue 27, round 25): configs/tuned-round25.toml trained once on
# seeds 2501-2505 (two at a time), then its one look at the test seeds beside TLACC: the tables,
# the typical starts and the runs without the safety checks, into results/tuned-round25/.
# TRAIN=path/to/train and COMPARE=path/to/compare override the workspace's release builds.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=checkpoints/tuned-r25
mkdir -p $OUT
train_one() {
  local s=$1
  [[ -f $OUT/seed$s/final.pasac ]] && return 0
  ${TRAIN:-target/release/examples/train} --config configs/tuned-round25.toml --seed "$s" \
    --out "$OUT/seed$s" --state-every 0 > "$OUT/.train-$s.log" 2>&1
  tail -n 1 "$OUT/.train-$s.log"
}
running=0
for s in 2501 2502 2503 2504 2505; do
  train_one "$s" &
  running=$((running + 1))
  if (( running >= 2 )); then wait -n; running=$((running - 1)); fi
done
wait
rm -f $OUT/.train-*.log
C=${COMPARE:-target/release/examples/compare}
ROW="pasac-tuned-r25=$OUT/seed*/final.pasac"
"$C" --controllers pasac,tlacc --checkpoint "$ROW" --out results/tuned-round25 --overwrite
"$C" --config configs/eval/typical-start.toml --controllers pasac,tlacc,rule --densities 0.11 \
  --collision-episodes 0 --checkpoint "$ROW" --out results/tuned-round25/typical-start --overwrite
"$C" --safety-checks off --controllers pasac,tlacc --checkpoint "$ROW" \
  --out results/tuned-round25/no-safety-checks --overwrite
