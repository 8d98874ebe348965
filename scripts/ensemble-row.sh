#!/usr/bin/env bash
# The `pasac-ens3` row (issue 27, round 24): five row seeds, each three t68 runs on seeds of its
# own (row seed i: 2401 + 3 (i - 1) + k, k = 0, 1, 2) acting as one through a manifest,
# checkpoints/ens3/seed<i>.toml (COMBINE=median or mean; round 24 chose it on validation traffic).
# JOBS=2 trains two members at a time; TRAIN=path/to/train overrides the workspace's release build.
set -euo pipefail
cd "$(dirname "$0")/.."
COMBINE=${COMBINE:-mean}
OUT=checkpoints/ens3
mkdir -p $OUT
train_one() {
  local s=$1
  [[ -f $OUT/run$s/final.pasac ]] && return 0
  ${TRAIN:-target/release/examples/train} --config configs/ensemble-members.toml --seed "$s" \
    --out "$OUT/run$s" --state-every 0 > "$OUT/.train-$s.log" 2>&1
  tail -n 1 "$OUT/.train-$s.log"
}
seeds=$(seq 2401 2415)
running=0
for s in $seeds; do
  train_one "$s" &
  running=$((running + 1))
  if (( running >= ${JOBS:-2} )); then wait -n; running=$((running - 1)); fi
done
wait
rm -f $OUT/.train-*.log
for i in 1 2 3 4 5; do
  a=$((2401 + 3 * (i - 1)))
  {
    echo "# pasac-ens3 row seed $i: three independent t68 runs (scripts/ensemble-row.sh)"
    echo "members = [\"run$a/final.pasac\", \"run$((a + 1))/final.pasac\", \"run$((a + 2))/final.pasac\"]"
    echo "accel = \"$COMBINE\""
  } > $OUT/seed$i.toml
done
ls $OUT
