#!/usr/bin/env bash
# Create .venv (if missing), install seaskim with its dev tools, compile ahead. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
stamp=.venv/.seaskim-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  .venv/bin/python -m pip install -q --upgrade pip 2>&1 | grep -v '^WARNING: Location' || true
  .venv/bin/python -m pip install -q -e '.[dev]' 2>&1 | grep -v '^WARNING: Location' || true
  # MAVProxy (tests/test_real_peers.py) without its GUI dependencies: on CPython for x86_64 or
  # aarch64 its wheel requires vtk, opencv-python and matplotlib>=3.9; headless it needs only
  # pymavlink, pyserial and numpy, which the dev extra brings.
  .venv/bin/python -m pip install -q --no-deps 'MAVProxy>=1.8.75,<1.9' 2>&1 \
    | grep -v '^WARNING: Location' || true
  .venv/bin/python -c "import seaskim, sitl_plant, autopilot, gcs_tools, pymavlink, rerun"
  .venv/bin/python -c "import mavsdk, serial, MAVProxy, dronekit"
  test -x .venv/bin/mavproxy.py
  touch "$stamp"
fi
# Compile the flight code into numba's cache once, ahead of the first flight (in parallel
# processes; about a second when nothing changed since the last time): `gcs warm --help`.
.venv/bin/gcs warm
