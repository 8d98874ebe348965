#!/usr/bin/env bash
# Where `compare`'s time goes for the default tuned row (issue 27's 2-minute gate): perf samples
# one seed's 100 episodes at 0.11 veh/s and prints the hottest symbols.
#   scripts/profile-compare.sh   # needs perf; about 15 s
set -euo pipefail
cd "$(dirname "$0")/.."
C=${COMPARE:-target/release/examples/compare}
data=$(mktemp)
perf record -F 999 -g -o "$data" "$C" --controllers pasac \
  --checkpoint "pasac-tuned=checkpoints/tuned-r25/seed2501/final.pasac" --densities 0.11 \
  --episodes 100 --collision-episodes 0 --out "$(mktemp -d)" --overwrite > /dev/null 2>&1
perf report -i "$data" --no-children --sort symbol 2>/dev/null | grep -E '^ +[0-9.]+%' | head -25
rm -f "$data"
