#!/usr/bin/env bash
# A tuned PASAC row trained once and looked at once on the test seeds (issue 27's protocol): CONFIG
# trained on each SEED (two at a time) into CHECKPOINTS/seed<S>/, then the row NAME beside TLACC:
# the tables, the typical starts and the run without the safety checks, into RESULTS/.
#   scripts/train-row.sh configs/tuned-round25.toml checkpoints/tuned-r25 pasac-tuned-r25 \
#     results/tuned-round25 2501 2502 2503 2504 2505
# TRAIN=path/to/train and COMPARE=path/to/compare override the workspace's release builds.
set -euo pipefail
cd "$(dirname "$0")/.."
CONFIG=$1 OUT=$2 NAME=$3 RESULTS=$4
shift 4
mkdir -p "$OUT"
train_one() {
  local s=$1
  [[ -f $OUT/seed$s/final.pasac ]] && return 0
  ${TRAIN:-target/release/examples/train} --config "$CONFIG" --seed "$s" \
    --out "$OUT/seed$s" --state-every 0 > "$OUT/.train-$s.log" 2>&1
  tail -n 1 "$OUT/.train-$s.log"
}
running=0
for s in "$@"; do
  train_one "$s" &
  running=$((running + 1))
  if (( running >= 2 )); then wait -n; running=$((running - 1)); fi
done
wait
rm -f "$OUT"/.train-*.log
C=${COMPARE:-target/release/examples/compare}
ROW="$NAME=$OUT/seed*/final.pasac"
"$C" --controllers pasac,tlacc --checkpoint "$ROW" --out "$RESULTS" --overwrite
"$C" --config configs/eval/typical-start.toml --controllers pasac,tlacc,rule --densities 0.11 \
  --collision-episodes 0 --checkpoint "$ROW" --out "$RESULTS/typical-start" --overwrite
"$C" --safety-checks off --controllers pasac,tlacc --checkpoint "$ROW" \
  --out "$RESULTS/no-safety-checks" --overwrite
