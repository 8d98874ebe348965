#!/usr/bin/env bash
# Round 26 (issue 27): t96 (t95 with a 15 s hold after a lane change) and t97 (t96 with its MPC
# solved once a decision) on the ten tuning seeds 101-110 and the 200 validation episodes at each
# flow, as round 25 screened t95 (scripts/round25-screen.sh, which this runs; its baselines again).
#   scripts/round26-screen.sh    # about 45 minutes on 2 cores
set -euo pipefail
cd "$(dirname "$0")/.."
exec scripts/round25-screen.sh t96-t95-hold15 t97-t96-solve-per-decision
