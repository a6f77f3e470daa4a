"""`gcs warm`: compile the flight code ahead into numba's cache (:mod:`gcs_tools.warm`)."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from gcs_tools.terminal import StatusLine
from gcs_tools.warm import TARGETS, warm
from seaskim.outcomes import ExitCode


def register(sub: Any) -> None:
    p = sub.add_parser(
        "warm", help="compile the flight code ahead (numba's cache), so flights start at once",
        description="Compile, or load from numba's cache, everything that gcs fly, gcs sim, "
                    "gcs reproduce and gcs campaign compile (the autopilot, the sitl-plant, "
                    "the in-process flight and its metrics), in parallel processes. A first "
                    "flight after an install or an update otherwise compiles for tens of "
                    "seconds. scripts/setup.sh runs it; run it yourself after an update or "
                    "with another NUMBA_CACHE_DIR (the cache then lives there instead of in "
                    "each package's __pycache__). On a warm cache it takes about a second. "
                    "Exit code 0, or 1 if a target failed (its error is printed).")
    p.add_argument("targets", nargs="*", metavar="TARGET",
                   help=f"what to compile: {', '.join(TARGETS)} (default: all)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes in parallel (default: one a core)")
    p.add_argument("--quiet", action="store_true", help="print only errors")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.workers is not None and args.workers < 1:
        print("gcs warm: error: --workers must be >= 1", file=sys.stderr)
        return ExitCode.USAGE
    unknown = [t for t in args.targets if t not in TARGETS]
    if unknown:
        print(f"gcs warm: error: unknown target {unknown[0]!r} (choose from "
              f"{', '.join(TARGETS)})", file=sys.stderr)
        return ExitCode.USAGE
    status = StatusLine(tty_every_s=0.5, log_every_s=10.0)
    where = os.environ.get("NUMBA_CACHE_DIR") or "each package's __pycache__"

    def say(line: str, ended: bool) -> None:
        if not args.quiet and (status.due() or ended):
            status.show(line)

    report = warm(args.targets or None, args.workers, say)
    status.close()
    for name, tail in report.failed.items():
        print(f"gcs warm: error: {name} failed:\n{tail}", file=sys.stderr)
    if report.failed:
        return ExitCode.FAILED
    if not args.quiet:
        slowest = max(report.seconds.values(), default=0.0)
        print(f"gcs warm: {len(report.seconds)} targets ready in {report.wall_s:.1f} s "
              f"(slowest {slowest:.1f} s); numba cache in {where}", file=sys.stderr)
    return ExitCode.OK
