#!/usr/bin/env bash
# One PASAC tuning trial (issue 27): train configs/tuning/<config>.toml on one tuning seed, then
# validate its final checkpoint on validation traffic (base seed 777, 30 episodes, 0.11 veh/s;
# never the test seeds) into results/tuning/<config>__seed<S>__<steps/1000>k.json.
#   scripts/tuning-trial.sh t14-t11-gamma0.99 102 50000
# Then: python3 scripts/tuning_table.py results/tuning/*.json > results/pasac-tuning.csv
set -euo pipefail
config=$1 seed=$2 steps=$3
tag="${config}__seed${seed}__$((steps / 1000))k"
work="${TUNING_WORK:-/tmp/tuning}/$tag"
# CHECKPOINT_EVERY=N keeps a checkpoint every N steps (for scripts/select_checkpoints.py); the
# learner's config is unchanged.
cfg="configs/tuning/$config.toml"
if [[ -n "${CHECKPOINT_EVERY:-}" ]]; then
  mkdir -p "$work"
  { echo "checkpoint_every = $CHECKPOINT_EVERY"; cat "$cfg"; } > "$work/config.toml"
  cfg="$work/config.toml"
fi
cargo run --release --quiet --example train -- --config "$cfg" \
  --seed "$seed" --steps "$steps" --out "$work/train" --state-every 0
# An ensemble's run (`members` > 1) leaves the manifest final.toml instead of final.pasac.
policy="$work/train/final.pasac"
[[ -f "$work/train/final.toml" ]] && policy="$work/train/final.toml"
cargo run --release --quiet --example compare -- --controllers pasac --densities 0.11 \
  --episodes 30 --seed 777 --collision-episodes 0 \
  --checkpoint "pasac-val=$policy" --out "$work/val" --overwrite > "$work/val.log"
cp "$work/val/results.json" "results/tuning/$tag.json"
echo "$tag: $(grep -m1 -i 'pasac-val' "$work/val.log" || true)"
