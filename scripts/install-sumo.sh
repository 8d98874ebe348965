#!/usr/bin/env bash
# Installs SUMO 1.28.0 (the eclipse-sumo wheel, ~500 MB) into a Python venv for the `sumo` feature
# of lanechange-traffic-sim, and prints the path of the `sumo` binary. Idempotent: a venv that
# already has the right version is left alone.
#
#   scripts/install-sumo.sh [VENV_DIR]     (default: <repo>/.venv-sumo)
#
# The backend finds the binary by itself at <repo>/.venv-sumo/bin/sumo; for another location set
# SUMO_BINARY=/path/to/sumo.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
venv="${1:-$repo/.venv-sumo}"
version="1.28.0"
python="${PYTHON:-python3}"

if [ ! -x "$venv/bin/python" ]; then
  echo "creating venv $venv" >&2
  "$python" -m venv "$venv"
fi
have="$("$venv/bin/python" -c 'import importlib.metadata as m; print(m.version("eclipse-sumo"))' 2>/dev/null || true)"
if [ "$have" != "$version" ]; then
  echo "installing eclipse-sumo==$version traci==$version into $venv" >&2
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    "eclipse-sumo==$version" "traci==$version"
fi
sumo="$venv/bin/sumo"
if [ ! -x "$sumo" ]; then
  echo "error: $sumo is missing after the install" >&2
  exit 1
fi
# The wheel's launcher finds SUMO_HOME by itself; check that the binary runs.
"$sumo" --version >/dev/null
echo "$sumo"
