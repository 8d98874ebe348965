#!/usr/bin/env bash
# The `pasac-tuned-r25` row (issue 27, round 25): configs/tuned-round25.toml trained once on
# seeds 2501-2505 (two at a time), then its one look at the test seeds beside TLACC: the tables,
# the typical starts and the runs without the safety checks, into results/tuned-round25/.
# TRAIN=path/to/train and COMPARE=path/to/compare override the workspace's release builds.
set -euo pipefail
cd "$(dirname "$0")/.."
exec scripts/train-row.sh configs/tuned-round25.toml checkpoints/tuned-r25 pasac-tuned-r25 \
  results/tuned-round25 2501 2502 2503 2504 2505
