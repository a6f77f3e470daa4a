#!/usr/bin/env bash
# Set up (first time) and run the whole test suite, then ruff and mypy.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export RERUN_ANALYTICS=0 XDG_CONFIG_HOME="${XDG_CONFIG_HOME:-$(mktemp -d)}"
.venv/bin/python -m pytest "$@"
.venv/bin/ruff check .
.venv/bin/mypy
