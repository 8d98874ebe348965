#!/usr/bin/env bash
# Round 24 (issue 27), after the row's test look: the pasac-ens3 row's fifteen members alone and
# its five ensembles on the 200 validation episodes at 0.11 veh/s (tags ens3-members__seed<S>__100k
# and pasac-ens3__seed<i>__100k in results/tuning/v200/). Needs scripts/ensemble-row.sh's runs.
# COMPARE=path/to/compare overrides the workspace's release build.
set -euo pipefail
cd "$(dirname "$0")/.."
C=--compare=${COMPARE:-target/release/examples/compare}
for s in $(seq 2401 2415); do
  python3 scripts/revalidate.py $C --tag "ens3-members__seed${s}__100k" checkpoints/ens3/run$s/final.pasac
done
for i in 1 2 3 4 5; do
  python3 scripts/revalidate.py $C --tag "pasac-ens3__seed${i}__100k" checkpoints/ens3/seed$i.toml
done
python3 scripts/revalidate.py --summary results/tuning/v200 > results/tuning/v200/summary.txt
grep -E '^(ens3-members|pasac-ens3),' results/tuning/v200/summary.txt
