#!/usr/bin/env bash
# Round 21 (issue 27): t68's runs acting as their own last 3 or 5 policies (t87-t90), validated at
# three flows. Needs round 19's retrained t68 runs (a checkpoint every 10k decisions):
#   for s in 101 102 103 104 105; do CHECKPOINT_EVERY=10000 scripts/tuning-trial.sh t68-t51-actor-average $s 100000; done
# COMPARE=path/to/compare overrides the workspace's release build; TRAIN=path/to/train the
# check's training (seed 101 under t87 itself); CHECK=0 skips it, DENSITIES="0.05 0.20" and
# ENS=another folder split the validations over two processes.
set -euo pipefail
ENS=${ENS:-/tmp/ens21}
W=${TUNING_WORK:-/tmp/tuning}
cd "$(dirname "$0")/.."
R=$W/t68-t51-actor-average__seed10[1-5]__100k
rm -rf $ENS; mkdir -p $ENS
# The check: t87's own run on seed 101 writes the manifest over the same bytes.
T=$W/t87-check
if [[ ${CHECK:-1} != 0 ]]; then
rm -rf $T
${TRAIN:-target/release/examples/train} --config configs/tuning/t87-t68-snapshots3.toml --seed 101 \
  --steps 100000 --out $T --state-every 0 > /dev/null
grep -q 'checkpoint_80000.pasac' $T/final.toml && grep -q 'checkpoint_90000.pasac' $T/final.toml
for f in checkpoint_80000.pasac checkpoint_90000.pasac final.pasac; do
  cmp $T/$f $W/t68-t51-actor-average__seed101__100k/train/$f
done
echo "t87 on seed 101: the manifest's members are t68's files byte for byte"
fi
python3 scripts/ensembles.py --snapshots 3 --name t87-t68-snapshots3 --out $ENS $R
python3 scripts/ensembles.py --snapshots 3 --combine mean --name t88-t87-mean --out $ENS $R
python3 scripts/ensembles.py --snapshots 5 --name t89-t68-snapshots5 --out $ENS $R
python3 scripts/ensembles.py --snapshots 5 --combine mean --name t90-t89-mean --out $ENS $R
C=--compare=${COMPARE:-target/release/examples/compare}
for d in ${DENSITIES:-0.11 0.05 0.20}; do
  case $d in 0.11) out=results/tuning/v200;; *) out=results/tuning/v200-d$d;; esac
  python3 scripts/revalidate.py $C --density $d --out $out $ENS/*.toml
done
echo ROUND21 DONE $(date +%T)
