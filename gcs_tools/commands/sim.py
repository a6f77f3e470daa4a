"""`gcs sim`: its command line; the flight itself is :func:`gcs_tools.sitl.run`."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from gcs_tools.commands.options import add_sea_options, height_mode_params
from gcs_tools.commands.review import add_rerun_options
from gcs_tools.review.live import with_rerun
from gcs_tools.sitl import checked_params, prepare_out, run
from seaskim.outcomes import ExitCode
from sitl_plant.faults import add_fault_options
from sitl_plant.honest import add_honest_options
from sitl_plant.preview import add_preview_options, preview_settings
from sitl_plant.sensor_options import add_sensor_options


def register(sub: Any) -> None:
    p = sub.add_parser(
        "sim", help="fly a two-process SITL flight (autopilot + sitl-plant over UDP)",
        description="Start the autopilot and the sitl-plant as separate processes talking "
                    "MAVLink 2 over UDP on 127.0.0.1 (free ports), fly the scenario in lockstep "
                    "(or paced with --speed), stop both, and write OUT/summary.json, "
                    "OUT/flight.tlog and the per-frame records. Exit code: 0 completed, "
                    "3 link lost, 4 impact with the sea, 5 diverged, 6 a process died, "
                    "7 stalled (left the flight envelope), 8 an output file could not be "
                    "written (disk full), 2 bad settings, 130 interrupted "
                    "(README: Exit codes).")
    add_sea_options(p)
    add_sensor_options(p)
    add_honest_options(p)
    add_fault_options(p)
    add_preview_options(p)
    p.add_argument("--out", type=Path, default=Path("runs/sim"), metavar="DIR",
                   help="output folder (default runs/sim)")
    p.add_argument("--speed", type=float, default=None, metavar="X",
                   help="paced: X times wall clock (1 = real time); default lockstep, as fast "
                        "as possible")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ",
                   help="control/sensor frame rate (default 100)")
    p.add_argument("--plant-port", type=int, default=0, help="plant-link port of the plant "
                                                            "(default: a free one)")
    p.add_argument("--autopilot-port", type=int, default=0,
                   help="plant-link port of the autopilot (default: a free one)")
    p.add_argument("--gcs-port", type=int, default=None, metavar="PORT",
                   help="the autopilot's GCS link port on 127.0.0.1 (ground stations connect "
                        "with udpout:127.0.0.1:PORT); default 14555, or a free port if that "
                        "one is taken")
    p.add_argument("--signing-key", type=Path, default=None, metavar="FILE",
                   help="sign the GCS link with this key file (see autopilot --help)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="autopilot parameter override (repeatable)")
    p.add_argument("--link-loss", type=float, default=0.0, metavar="P",
                   help="inject loss on the plant link")
    p.add_argument("--link-dup", type=float, default=0.0, metavar="P",
                   help="inject duplication on the plant link")
    p.add_argument("--link-reorder", type=float, default=0.0, metavar="P",
                   help="inject reordering on the plant link")
    p.add_argument("--link-timeout", type=float, default=None, metavar="S",
                   help="wall seconds of silence before either side declares the link lost "
                        "(default 0.5 with --speed, 5 in lockstep, where a busy machine may "
                        "stall a process without anything being wrong)")
    p.add_argument("--quiet", action="store_true", help="print only the summary")
    add_rerun_options(p)
    # SIGINT, SIGTERM and SIGHUP only set seaskim.procutil.STOP, which run() polls
    p.set_defaults(func=_refuse_bad_args(with_rerun(run)), stops_on_flag=True)


def _refuse_bad_args(
        command: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Exit 2 with the reason before anything starts (no process, no file) on a bad setting.
    Ctrl-C, SIGTERM and SIGHUP (``timeout``, ``kill``, a closed terminal) only set
    ``seaskim.procutil.STOP`` (installed by ``gcs``); the flight polls it and stops: both
    processes stopped, the records and ``flight.rrd`` closed and complete, exit 130."""

    def checked(args: argparse.Namespace) -> int:
        try:
            check_settings(args)
        except ValueError as e:  # ParamError included
            print(f"gcs sim: error: {e}", file=sys.stderr)
            return ExitCode.USAGE
        try:
            prepare_out(args.out)
        except OSError as e:  # a file, not a folder; no permission; read-only; full
            print(f"gcs sim: error: cannot prepare --out {args.out}: {e}", file=sys.stderr)
            return ExitCode.WRITE_FAILED
        return command(args)
    return checked


def check_settings(args: argparse.Namespace) -> None:
    """Add ``--height-mode``'s parameter to ``args.param`` and set ``args.checked_params``
    (what :func:`gcs_tools.sitl.run` flies with) and ``args.preview_sensor`` (the forward-
    looking sensor's settings), checked by the processes' own validators;
    ValueError (a ParamError included) names what is refused."""
    args.param = [*args.param, *(f"{k}={v:g}" for k, v in height_mode_params(args).items())]
    args.checked_params = checked_params(args)
    args.preview_sensor = preview_settings(args)


def flight(args: argparse.Namespace) -> int:
    """The flight ``gcs sim`` flies once its settings are checked (:func:`check_settings`) and
    ``--out`` is prepared: :func:`gcs_tools.sitl.run` with ``--rerun``'s logging around it."""
    return with_rerun(run)(args)

