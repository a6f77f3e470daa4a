"""`autopilot`: the NDO-backstepping height/pitch autopilot as a MAVLink process."""

from __future__ import annotations

import os

from seaskim.procutil import STOP, safe_std_streams

STOP.install()  # before the heavy imports: a Ctrl-C from here on stops cleanly, no traceback
safe_std_streams()  # a closed pipe (gcs sim killed) or a full disk never raises in a print

# One compute thread per process: parallelism here is by processes (plant, autopilot, pool
# workers). A BLAS thread pool spinning beside the lockstep loop only steals its core.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import sys
from pathlib import Path

from autopilot.params import BY_NAME, CONTROLLERS, ParamError, ParamSet, for_paper
from autopilot.process import SPIN_DEFAULT_S, ProcessOptions, run
from autopilot.reference import PaperScenario
from autopilot.vehicle import Vehicle
from seaskim.cli import apply_toml_defaults, parse_addr
from seaskim.compile_progress import CompileSteps
from seaskim.outcomes import ExitCode
from seaskim.procutil import ParentGone, add_link_guard_options, link_guard
from seaskim.signing import load_signing_key
from seaskim.wire import frame_period_us


def _param(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    if name not in BY_NAME:
        raise argparse.ArgumentTypeError(f"unknown parameter {name!r} (see docs/parameters.md)")
    try:
        return name, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name}: {value!r} is not a number") from None


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="autopilot",
        description="Height/pitch autopilot (NDOAB and the paper's comparison controllers). "
                    "Answers each plant frame (ODOMETRY + LOCAL_POSITION_NED) with "
                    "HIL_ACTUATOR_CONTROLS. Prints 'READY plant_link=HOST:PORT' on stdout once "
                    "listening. See docs/protocol.md and docs/parameters.md.",
        epilog="Exit codes: 0 stopped by SIGINT/SIGTERM/SIGHUP, 2 usage, 3 link lost (with "
               "--exit-on-link-loss), 8 an output file could not be written (disk full) "
               "(docs/architecture.md, 'Failure behaviour').")
    p.add_argument("--config", type=Path, help="TOML file; its [autopilot] table sets defaults")
    p.add_argument("--bind", type=parse_addr, default=("127.0.0.1", 0), metavar="HOST:PORT",
                   help="plant-link address to listen on (default 127.0.0.1, any free port)")
    p.add_argument("--gcs-bind", type=parse_addr, default=("127.0.0.1", 14555),
                   metavar="HOST:PORT",
                   help="GCS link: where ground stations reach the vehicle (MAVProxy "
                        "--master=udpout:HOST:PORT, MAVSDK udpout://HOST:PORT); default "
                        "127.0.0.1:14555")
    p.add_argument("--gcs-target", type=parse_addr, action="append", default=None,
                   metavar="HOST:PORT",
                   help="also push telemetry to this listening ground station (repeatable; "
                        "default 127.0.0.1:14550, where QGroundControl/MAVProxy udpin listen)")
    p.add_argument("--gcs-port-fallback", action="store_true",
                   help="if the --gcs-bind port is taken, bind a free one (printed in READY)")
    p.add_argument("--no-gcs", action="store_true", help="no GCS link at all")
    p.add_argument("--spin", type=float, default=SPIN_DEFAULT_S, metavar="S",
                   help="poll the plant link (busy-wait) while its last datagram is younger "
                        "than S seconds: in lockstep the next frame comes within microseconds, "
                        "and polling makes the exchange ~3x faster; 0 = always sleep in select "
                        f"(default {SPIN_DEFAULT_S:g}; gcs sim passes 0 when paced)")
    p.add_argument("--signing-key", type=Path, default=None, metavar="FILE",
                   help="MAVLink 2 signing on the GCS link: 64 hex digits or a passphrase "
                        "(sha256, as MAVProxy's 'signing setup'); unsigned, wrongly signed "
                        "and replayed packets are then rejected and counted")
    p.add_argument("--sysid", type=int, default=1, help="vehicle system id (default 1)")
    p.add_argument("--controller", default="ndoab", choices=CONTROLLERS,
                   help="controller (sets CTRL_TYPE; default ndoab)")
    p.add_argument("--paper-gains", type=int, default=7, metavar="LEVEL",
                   help="use Table 4's Kh/Khd for this sea level (default 7)")
    p.add_argument("--param", type=_param, action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter (repeatable), e.g. --param NDO_L0=2")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ",
                   help="control rate = plant frame rate (default 100)")
    p.add_argument("--initial-height", type=float, default=50.0, metavar="M",
                   help="scenario: height held at the start (default 50)")
    p.add_argument("--final-height", type=float, default=15.0, metavar="M",
                   help="scenario: height after the descent (default 15)")
    p.add_argument("--cruise-time", type=float, default=40.0, metavar="S",
                   help="scenario: cruise before the descent (default 40)")
    p.add_argument("--descent-time", type=float, default=80.0, metavar="S",
                   help="scenario: quintic descent duration (default 80)")
    p.add_argument("--plant-timeout", type=float, default=0.5, metavar="S",
                   help="wall seconds of plant silence before the link is reported lost")
    p.add_argument("--exit-on-link-loss", action="store_true",
                   help="exit with code 3 when the plant link is lost (gcs sim uses this)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="write autopilot_debug.f64/.json and autopilot_summary.json here")
    add_link_guard_options(p)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    apply_toml_defaults(parser, argv, "autopilot")
    args = parser.parse_args(argv)
    try:
        overrides = for_paper(args.controller, args.paper_gains)
        overrides.update(dict(args.param))
        params = ParamSet(overrides)
        scenario = PaperScenario(args.initial_height, args.final_height, args.cruise_time,
                                 args.descent_time, 1e9)
        try:
            frame_us = frame_period_us(args.rate)
        except ValueError as e:
            raise ValueError(f"--rate: {e}") from None
    except (ParamError, ValueError) as e:
        print(f"autopilot: error: {e}", file=sys.stderr)
        return ExitCode.USAGE
    try:
        key = load_signing_key(args.signing_key) if args.signing_key else None
    except (OSError, ValueError) as e:
        print(f"autopilot: error: --signing-key: {e}", file=sys.stderr)
        return ExitCode.USAGE
    try:
        plant_key = link_guard(args)
    except (OSError, ValueError) as e:
        print(f"autopilot: error: --plant-signing-key: {e}", file=sys.stderr)
        return ExitCode.USAGE
    except ParentGone:
        return ExitCode.OK
    if not 1 <= args.sysid <= 255:
        print(f"autopilot: error: --sysid must be 1-255, got {args.sysid}", file=sys.stderr)
        return ExitCode.USAGE
    steps = CompileSteps("autopilot", 3)  # a cold start compiles for tens of seconds
    with steps.step("the controller"):
        vehicle = Vehicle(params, scenario, frame_us * 1e-6)
    if STOP:  # a signal during the imports or that compile: no more compiling, no READY
        steps.finish()
        print(f"autopilot: stopped by {STOP.signame} before it was ready", file=sys.stderr,
              flush=True)
        return ExitCode.OK
    targets = tuple(args.gcs_target) if args.gcs_target is not None else (("127.0.0.1", 14550),)
    opts = ProcessOptions(plant_bind=args.bind, sysid=args.sysid,
                          gcs_bind=None if args.no_gcs else args.gcs_bind,
                          gcs_port_fallback=args.gcs_port_fallback, spin_s=args.spin,
                          gcs_targets=() if args.no_gcs else targets, signing_key=key,
                          plant_timeout_s=args.plant_timeout,
                          exit_on_link_loss=args.exit_on_link_loss, out_dir=args.out,
                          plant_signing_key=plant_key)
    return run(vehicle, frame_us, opts, steps=steps)


if __name__ == "__main__":
    _code = main()
    STOP.ignore_from_now()  # done: a late signal must not kill it in Python's finalisation
    sys.exit(_code)
