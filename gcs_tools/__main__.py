"""`gcs`: the ground-side command line (run `gcs --help`)."""

from __future__ import annotations

import signal

from seaskim.procutil import STOP

_CALLER_HANDLERS = {s: signal.getsignal(s) for s in STOP.SIGNALS}
# Before the heavy imports: a Ctrl-C or SIGTERM from here on only sets the flag (never a
# KeyboardInterrupt traceback out of an import); main() answers it with exit 130.
STOP.install()

import os  # noqa: E402

# One compute thread per process: parallelism here is by processes (plant, autopilot, pool
# workers). A BLAS thread pool spinning beside the lockstep loop only steals its core.
# Environment variables, not threadpoolctl: they must also reach the processes gcs starts
# (sitl-plant, autopilot) and be set before numpy loads its BLAS.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
# rerun's allocator (mimalloc, in rerun_bindings) gives freed pages back at once instead of
# after 1 s: its threads sleep between batches, so the delayed purge rarely ran, and with the
# file sink's footer index interleaved, gcs sim's RSS grew with the flight (~30 MB per 4
# simulated hours; docs/benchmarks.md, 2026-12-24). Read when rerun is first imported.
os.environ.setdefault("MIMALLOC_PURGE_DELAY", "0")

import sys  # noqa: E402

from gcs_tools.commands import build_parser  # noqa: E402
from seaskim.outcomes import ExitCode  # noqa: E402
from sitl_plant.honest import resolve_encounter  # noqa: E402


def main(argv: list[str] | None = None, process_exit: bool = False) -> int:
    """Run one gcs command; its exit code. Called in-process (tests, scripts), it leaves the
    caller's signal handlers and an unset stop flag behind; with ``process_exit`` (the
    ``gcs`` command itself, which exits next) the stop signals are ignored instead: the
    command is over, and a late Ctrl-C must not turn its exit code into a KeyboardInterrupt
    or a death by SIGTERM (seaskim.procutil.StopFlag.ignore_from_now)."""
    STOP.install()  # idempotent (main() may be called without the import above)
    try:
        return _main(argv)
    finally:
        if process_exit:
            STOP.ignore_from_now()
        else:
            STOP.clear()
            for s, handler in _CALLER_HANDLERS.items():
                if handler is not None:
                    signal.signal(s, handler)


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    resolve_encounter(args)
    if not getattr(args, "func", None):
        parser.print_help()
        return ExitCode.USAGE
    if not getattr(args, "stops_on_flag", False):
        # The other commands stop on KeyboardInterrupt, even when started with SIGINT ignored
        # (a background job of a non-interactive shell): Python keeps an ignored SIGINT
        # ignored at start-up. SIGTERM and SIGHUP keep their default (end the process).
        signal.signal(signal.SIGINT, signal.default_int_handler)
        for s in (signal.SIGTERM, signal.SIGHUP):
            signal.signal(s, signal.SIG_DFL)
    # `gcs sim` polls the flag between its steps (gcs_tools.sitl.launch).
    try:
        if STOP:  # a signal during the imports or the parsing
            raise KeyboardInterrupt(STOP.signame)
        return int(args.func(args))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return ExitCode.INTERRUPTED


def _exit(code: int) -> None:
    """Exit with ``code``; past a rerun recording whose writer failed, without finalising
    it (rerun would block on it for ever: gcs_tools.review.simlive.STUCK_RECORDINGS)."""
    simlive = sys.modules.get("gcs_tools.review.simlive")
    if simlive is not None and simlive.STUCK_RECORDINGS:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


def run() -> None:
    """The ``gcs`` command (console script and ``python -m gcs_tools``)."""
    _exit(main(process_exit=True))


if __name__ == "__main__":
    run()
