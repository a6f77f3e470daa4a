"""`gcs`: the ground-side command line (run `gcs --help`)."""

from __future__ import annotations

import os

# One compute thread per process: parallelism here is by processes (plant, autopilot, pool
# workers). A BLAS thread pool spinning beside the lockstep loop only steals its core.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import importlib
import signal
import sys

# Each module registers its own sub-command: register(subparsers) -> None, and sets
# `func` (args -> exit code) on its parser.
_COMMAND_MODULES = ("gcs_tools.sim", "gcs_tools.vehicle_cli", "gcs_tools.cli_fly",
                    "gcs_tools.reproduce", "gcs_tools.campaign", "gcs_tools.cli_review")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gcs",
        description="seaskim ground tools: fly SITL flights, reproduce the paper's experiment, "
                    "command and watch the autopilot.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    # Ctrl-C must stop every gcs command, even when started with SIGINT ignored (a background
    # job of a non-interactive shell, or a parent that ignores it): Python keeps an ignored
    # SIGINT ignored at start-up.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
