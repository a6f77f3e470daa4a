"""Run the test suite on a busy machine: N CPU-bound loops beside it (issue 24 item 7).

    .venv/bin/python scripts/busy_suite.py [--runs 3] [--busy 2] [--log-dir DIR]
        [--json FILE] [-- PYTEST_ARGS ...]

Starts ``--busy`` processes that spin on the CPU (``while True: pass``, at the same niceness
as the suite), then runs the suite (``python -m pytest`` with the environment of
``scripts/test.sh``) ``--runs`` times in a row, stopping at the first run that fails. Each
run's output goes to ``DIR/run-K.log``; a table of the runs (exit code, passed / failed /
errors, wall time, the load average) is printed and, with ``--json``, written. The loops are
stopped however the script ends (also on Ctrl-C). Exit 0 when every run passed, 1 otherwise.

Use it before you trust a test that waits: a test that passes on a quiet machine and fails
here waits on a wall-clock guess instead of an event or simulated time.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUSY_LOOP = "while True:\n    pass\n"


def _counts(log: str) -> dict[str, int]:
    """The counts of pytest's last summary line (``N passed, M failed, ... in S s``)."""
    lines = [ln for ln in log.splitlines() if re.search(r"\d+ (passed|failed|error)", ln)]
    if not lines:
        return {}
    return {k: int(n) for n, k in re.findall(
        r"(\d+) (passed|failed|errors?|skipped|xfailed|xpassed|deselected)", lines[-1])}


def main() -> int:
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Arguments after -- go to pytest (for example -- -k mavsdk).")
    p.add_argument("--runs", type=int, default=3, help="suite runs in a row (default 3)")
    p.add_argument("--busy", type=int, default=2,
                   help="CPU-bound loops beside the suite (default 2)")
    p.add_argument("--log-dir", type=Path, default=None,
                   help="where run-K.log goes (default: a new temporary directory)")
    p.add_argument("--json", type=Path, default=None, help="write the table as JSON")
    args, pytest_args = p.parse_known_args()
    if pytest_args and pytest_args[0] == "--":
        pytest_args = pytest_args[1:]
    if args.runs < 1 or args.busy < 0:
        p.error("--runs must be >= 1 and --busy >= 0")
    log_dir = args.log_dir or Path(tempfile.mkdtemp(prefix="busy-suite-"))
    log_dir.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, RERUN_ANALYTICS="0",
               XDG_CONFIG_HOME=os.environ.get("XDG_CONFIG_HOME") or tempfile.mkdtemp())
    # Ctrl-C, and SIGTERM alike, stop the runs and the loops (a shell's background job starts
    # with SIGINT ignored: Python then installs no handler of its own)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    loops = [subprocess.Popen([sys.executable, "-c", BUSY_LOOP]) for _ in range(args.busy)]
    rows: list[dict[str, object]] = []
    try:
        for k in range(1, args.runs + 1):
            log_path = log_dir / f"run-{k}.log"
            print(f"run {k}/{args.runs}: pytest {' '.join(pytest_args)} beside {args.busy} "
                  f"busy loops -> {log_path}", flush=True)
            t0 = time.monotonic()
            with open(log_path, "w") as log:
                rc = subprocess.call([sys.executable, "-m", "pytest", *pytest_args],
                                     cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
            wall_s = time.monotonic() - t0
            alive = sum(lp.poll() is None for lp in loops)
            row = {"run": k, "rc": rc, "wall_s": round(wall_s, 1),
                   "load_1min": round(os.getloadavg()[0], 2), "busy_alive": alive,
                   **_counts(log_path.read_text(errors="replace")), "log": str(log_path)}
            rows.append(row)
            print(f"  rc {rc}  {row.get('passed', 0)} passed  {row.get('failed', 0)} failed"
                  f"  {row.get('errors', row.get('error', 0))} errors  {wall_s:.0f} s"
                  f"  load {row['load_1min']}  busy loops alive {alive}/{args.busy}",
                  flush=True)
            if rc != 0:
                break
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    finally:
        for lp in loops:
            lp.kill()
            lp.wait()
    ok = len(rows) == args.runs and all(r["rc"] == 0 for r in rows)
    print(f"{'PASS' if ok else 'FAIL'}: {sum(r['rc'] == 0 for r in rows)}/{args.runs} runs "
          f"passed beside {args.busy} busy loops")
    if args.json:
        args.json.write_text(json.dumps({"busy": args.busy, "runs": rows, "ok": ok},
                                        indent=2) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
