"""100 SIGINT / SIGTERM at random moments of real ``gcs sim`` flights (issue 12 item 8, issue 24
item 4).

    .venv/bin/python benchmarks/gcs_sim_signals.py [--n 100] [--seed 0] [--to group|gcs]
        [--signal random|int|term] [--json FILE]

``--to group`` (default): each trial is tests/simsignals.py's ``group_signal_trial`` (as
tests/test_gcs_sim_signals.py runs 12 of): gcs sim leads its own process group and the whole
group gets the signal, as a terminal's Ctrl-C sends it, at a random phase told by the flight's
events (gcs importing, the autopilot starting or compiling, the plant starting, mid-flight at
a random row, after the plant's end); rerun on or off, --quiet or not, lockstep or paced at
random. ``--to gcs``: the older trial, gcs alone gets the signal 0-4 s after its stop flag is
in place (``signal_trial``). Counts the exit codes (by phase) and every trial that misbehaved
(an exit other than 130/0, 6 above all; a traceback; a JSON file that does not parse; no
summary.json after gcs had started a child; a torn record; a temporary file or a child left
behind).
"""

from __future__ import annotations

import argparse
import collections
import json
import random
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.simsignals import group_signal_trial, signal_trial  # noqa: E402


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--to", choices=("group", "gcs"), default="group",
                   help="signal the whole process group (default) or gcs alone")
    p.add_argument("--signal", choices=("random", "int", "term"), default="random",
                   help="SIGINT or SIGTERM at random (default), or that one every trial "
                        "(--to group only)")
    p.add_argument("--json", type=Path, default=None)
    args = p.parse_args()
    rng = random.Random(args.seed)
    sig = {"random": None, "int": signal.SIGINT, "term": signal.SIGTERM}[args.signal]
    signals: collections.Counter[str] = collections.Counter()
    codes: collections.Counter[int] = collections.Counter()
    by_phase: dict[str, collections.Counter[int]] = collections.defaultdict(
        collections.Counter)
    bad: list[dict[str, Any]] = []
    t0 = time.monotonic()
    for i in range(args.n):
        with tempfile.TemporaryDirectory() as d:
            t = group_signal_trial(Path(d), rng, sig=sig) if args.to == "group" else \
                signal_trial(Path(d), rng)
        codes[t.code] += 1
        signals[t.signame] += 1
        by_phase[getattr(t, "phase", "random delay")][t.code] += 1
        if t.problems:
            bad.append({"trial": i, **t.__dict__})
            print(f"trial {i}: {t}", file=sys.stderr, flush=True)
        elif (i + 1) % 10 == 0:
            print(f"{i + 1} trials, {len(bad)} misbehaved, {time.monotonic() - t0:.0f} s",
                  file=sys.stderr, flush=True)
    result = {"trials": args.n, "seed": args.seed, "to": args.to, "signals": dict(signals),
              "exit_codes": dict(codes),
              "exit_codes_by_phase": {k: dict(v) for k, v in sorted(by_phase.items())},
              "exit_6": codes.get(6, 0), "misbehaved": len(bad), "failures": bad,
              "wall_s": round(time.monotonic() - t0, 1)}
    print(json.dumps({k: v for k, v in result.items() if k != "failures"}))
    if args.json:
        args.json.write_text(json.dumps(result, indent=2))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
