#!/usr/bin/env bash
# Round 23 (issue 27): pairs of t68's 50k-decision checkpoints acting as one, validated at three
# flows. Needs round 19's retrained t68 runs (scripts/round19-screen.sh says how).
# COMPARE=path/to/compare overrides the workspace's release build.
set -euo pipefail
ENS=${ENS:-/tmp/ens23}
cd "$(dirname "$0")/.."
R=${TUNING_WORK:-/tmp/tuning}/t68-t51-actor-average__seed10[1-5]__100k
rm -rf $ENS; mkdir -p $ENS
python3 scripts/ensembles.py --size 2 --combine mean --checkpoint checkpoint_50000.pasac --out $ENS $R
C=--compare=${COMPARE:-target/release/examples/compare}
S50=$(ls -d $R | sed 's#$#/train/checkpoint_50000.pasac#')
for d in 0.11 0.05 0.20; do
  case $d in 0.11) out=results/tuning/v200;; *) out=results/tuning/v200-d$d;; esac
  python3 scripts/revalidate.py $C --density $d --out $out $S50
  python3 scripts/revalidate.py $C --density $d --out $out $ENS/*.toml
done
echo SCREEN DONE $(date +%T)
