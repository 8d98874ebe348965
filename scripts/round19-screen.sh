#!/usr/bin/env bash
# Round 19 (issue 27): ensembles of t68's five tuning runs, validated at three flows. First retrain
# the runs with a checkpoint every 10k decisions (bit for bit t68's):
#   for s in 101 102 103 104 105; do CHECKPOINT_EVERY=10000 scripts/tuning-trial.sh t68-t51-actor-average $s 100000; done
# COMPARE=path/to/compare overrides the workspace's release build.
set -euo pipefail
ENS=${ENS:-/tmp/ens}
cd "$(dirname "$0")/.."
R=${TUNING_WORK:-/tmp/tuning}/t68-t51-actor-average__seed10[1-5]__100k
rm -rf $ENS; mkdir -p $ENS
python3 scripts/ensembles.py --size 3 --out $ENS $R
python3 scripts/ensembles.py --size 3 --checkpoint checkpoint_30000.pasac --out $ENS $R
python3 scripts/ensembles.py --size 5 --out $ENS $R
python3 scripts/ensembles.py --size 5 --checkpoint checkpoint_30000.pasac --out $ENS $R
python3 scripts/ensembles.py --size 3 --combine mean --out $ENS $R
python3 scripts/ensembles.py --size 3 --combine mean --checkpoint checkpoint_30000.pasac --out $ENS $R
C=--compare=${COMPARE:-target/release/examples/compare}
S30=$(ls -d $R | sed 's#$#/train/checkpoint_30000.pasac#')
for d in 0.11 0.05 0.20; do
  case $d in 0.11) out=results/tuning/v200;; *) out=results/tuning/v200-d$d;; esac
  python3 scripts/revalidate.py $C --density $d --out $out $S30
  python3 scripts/revalidate.py $C --density $d --out $out $ENS/*median*.toml
done
python3 scripts/revalidate.py $C --out results/tuning/v200 $ENS/*mean*.toml
echo SCREEN DONE $(date +%T)
