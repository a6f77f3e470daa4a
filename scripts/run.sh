#!/usr/bin/env bash
# Set up (first time) and fly the default SITL flight: the paper's level-7 scenario.
# Extra arguments go to `gcs sim` (see `gcs sim --help`).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export RERUN_ANALYTICS=0
exec .venv/bin/gcs sim --out runs/default "$@"
