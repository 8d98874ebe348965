#!/usr/bin/env bash
# Round 27 (issue 27): t99-t101, t95 with a margin for a lane change (TrainConfig::change_margin),
# on t95's ten tuning runs (seeds 101-110) and the 200 validation episodes at each flow.
#
# Training ignores the margin, so training a margin config on a seed gives t95's run on that seed
# byte for byte: each run here is t95's final checkpoint with the margin written into its
# train_config.json (what `train` would have written). Then, as scripts/tuning-trial.sh and
# scripts/round22-validate.sh do for a trained run, the 30-episode validation and the three
# 200-episode ones. Needs t95's runs in $TUNING_WORK (default /tmp/tuning; make them with
# scripts/round25-screen.sh t95-t94-dead-zone).
#   scripts/round27-margins.sh    # about 15 minutes on 2 cores
set -euo pipefail
cd "$(dirname "$0")/.."
work=${TUNING_WORK:-/tmp/tuning}
C=${COMPARE:-target/release/examples/compare}
seeds=(101 102 103 104 105 106 107 108 109 110)
for cfg in t99-t95-margin0.05 t100-t95-margin0.15 t101-t95-margin0.3; do
  margin=$(python3 -c 'import sys, tomllib; print(tomllib.load(open(sys.argv[1], "rb"))["change_margin"])' \
    "configs/tuning/$cfg.toml")
  for s in "${seeds[@]}"; do
    from="$work/t95-t94-dead-zone__seed${s}__100k/train"
    tag="${cfg}__seed${s}__100k"
    to="$work/$tag/train"
    mkdir -p "$to"
    cp "$from/final.pasac" "$to/final.pasac"
    python3 - "$from/train_config.json" "$to/train_config.json" "$margin" <<'PY'
import json, sys
cfg = json.load(open(sys.argv[1]))
assert "change_margin" not in cfg, "t95's run has no margin"
cfg["change_margin"] = float(sys.argv[3])
json.dump(cfg, open(sys.argv[2], "w"), indent=2)
PY
    "$C" --controllers pasac --densities 0.11 --episodes 30 --seed 777 --collision-episodes 0 \
      --checkpoint "pasac-val=$to/final.pasac" --out "$work/$tag/val" --overwrite > "$work/$tag/val.log"
    cp "$work/$tag/val/results.json" "results/tuning/$tag.json"
  done
  COMPARE=$C scripts/round22-validate.sh "$cfg" "${seeds[@]}"
done
