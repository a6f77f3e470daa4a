"""`sitl-plant`: the simulated aircraft, sea and radar, in lockstep with an autopilot."""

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
import math
import sys
from pathlib import Path

from seaskim.cli import apply_toml_defaults, parse_addr
from seaskim.linkfaults import LinkFaults
from seaskim.outcomes import ExitCode
from seaskim.procutil import ParentGone as _ParentGone
from seaskim.procutil import add_link_guard_options, link_guard
from sitl_plant.faults import add_fault_options, fault_settings
from sitl_plant.honest import add_honest_options, honest_settings, resolve_encounter
from sitl_plant.plant import PlantConfig
from sitl_plant.preview import add_preview_options, preview_settings
from sitl_plant.process import STARTUP_TIMEOUT_S, RunOptions, run
from sitl_plant.sensor_options import add_sensor_options, sensor_settings
from sitl_plant.waves import ENCOUNTERS, PRESETS, sea_state


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="sitl-plant",
        description="Longitudinal flight dynamics, JONSWAP sea and radar altimeter. Sends "
                    "ODOMETRY + LOCAL_POSITION_NED each frame to the autopilot and steps when "
                    "its HIL_ACTUATOR_CONTROLS for that frame arrives (lockstep), or paces "
                    "frames at wall-clock speed with --speed. See docs/protocol.md.",
        epilog="Exit codes: 0 completed, 2 usage, 3 link lost, 4 impact, 5 diverged, 6 an "
               "output file could not be written (disk full), 130 stopped by SIGINT/SIGTERM/"
               "SIGHUP (docs/architecture.md, 'Failure behaviour').")
    p.add_argument("--config", type=Path, help="TOML file; its [plant] table sets defaults "
                                                "for these flags (keys = flag names with _)")
    p.add_argument("--autopilot", type=parse_addr, required=False, default=None,
                   metavar="HOST:PORT", help="the autopilot's plant-link address (required)")
    p.add_argument("--bind", type=parse_addr, default=("127.0.0.1", 0), metavar="HOST:PORT",
                   help="local address of the plant link (default 127.0.0.1, any free port)")
    p.add_argument("--sysid", type=int, default=1, help="vehicle system id (default 1)")
    p.add_argument("--sea-state", type=int, default=7, choices=range(1, 9), metavar="N",
                   help="sea level 1-8 (default 7)")
    p.add_argument("--preset", default="paper", choices=PRESETS, help="wave preset")
    p.add_argument("--encounter", default=None, choices=ENCOUNTERS,
                   help="fixed point (paper) or head/following seas at forward speed "
                        "(default: head if --heading-deg is given, else fixed)")
    p.add_argument("--hs", type=float, default=None, metavar="M",
                   help="override the significant wave height (m)")
    p.add_argument("--seed", type=int, default=0, help="sea and sensor seed")
    p.add_argument("--duration", type=float, default=708.0, metavar="S",
                   help="simulated seconds to fly (default 708)")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ",
                   help="sensor/actuator frame rate (default 100)")
    p.add_argument("--physics-rate", type=float, default=100.0, metavar="HZ",
                   help="RK4 rate, a whole multiple of --rate (default 100)")
    p.add_argument("--cruise-speed", type=float, default=25.0, metavar="M/S",
                   help="trimmed initial speed V0 (default 25)")
    p.add_argument("--initial-height", type=float, default=50.0, metavar="M",
                   help="initial height above mean sea level (default 50)")
    add_sensor_options(p)
    add_honest_options(p)
    add_fault_options(p)
    add_preview_options(p)
    p.add_argument("--hold-from", type=float, default=120.0, metavar="S",
                   help="when the flight's hold phase begins (s; default 120, the paper "
                        "scenario's): a random fault onset (--fault KIND:r) is drawn between "
                        "it and --duration")
    p.add_argument("--speed", type=float, default=None, metavar="X",
                   help="pace frames at X times wall clock (1.0 = real time), holding the last "
                        "actuators when a reply is late; default: lockstep, as fast as possible")
    p.add_argument("--no-spin", action="store_true",
                   help="in lockstep, sleep in recv while waiting for the reply instead of "
                        "busy-waiting (slower: a wake-up costs ~35 us; saves a core)")
    p.add_argument("--retransmit-ms", type=float, default=2.0,
                   help="re-send a frame's sensors when no reply came in this long (default 2)")
    p.add_argument("--link-timeout", type=float, default=None, metavar="S",
                   help="wall seconds without any reply before the link is declared lost "
                        "(default 0.5 with --speed, 5 in lockstep)")
    p.add_argument("--startup-timeout", type=float, default=STARTUP_TIMEOUT_S, metavar="S",
                   help="wall seconds to wait for the autopilot's first reply (default "
                        f"{STARTUP_TIMEOUT_S:g}: an autopilot started at the same time on a "
                        "cold numba cache compiles for tens of seconds first; gcs sim starts "
                        "the plant only once the autopilot is ready); 0 waits for ever")
    p.add_argument("--link-loss", type=float, default=0.0, metavar="P",
                   help="inject datagram loss on the plant link (both directions)")
    p.add_argument("--link-dup", type=float, default=0.0, metavar="P",
                   help="inject datagram duplication")
    p.add_argument("--link-reorder", type=float, default=0.0, metavar="P",
                   help="inject datagram reordering")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="write plant_truth.f64/.json, flight.tlog, plant_summary.json here")
    add_link_guard_options(p)
    return p


def config_from_args(args: argparse.Namespace) -> PlantConfig:
    sea = sea_state(args.sea_state, args.preset)
    sensors = sensor_settings(args, args.preset)
    if args.hs is not None:
        sea = type(sea)(args.hs, sea.fp_hz, sea.gamma, sea.sigma)
    return PlantConfig(
        sea=sea, encounter=args.encounter, seed=args.seed,
        altimeter=sensors.altimeter, ins=sensors.ins, wave_cutoff_fp=sensors.wave_cutoff_fp,
        n_wave_components=sensors.n_wave_components,
        cruise_speed_m_s=args.cruise_speed, initial_height_m=args.initial_height,
        sensor_rate_hz=args.rate, physics_rate_hz=args.physics_rate,
        honest=honest_settings(args, args.preset, args.sea_state),
        faults=fault_settings(args), hold_from_s=args.hold_from, duration_s=args.duration,
        preview=preview_settings(args))


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    apply_toml_defaults(parser, argv, "plant")
    args = parser.parse_args(argv)
    resolve_encounter(args)
    if args.autopilot is None:
        parser.error("--autopilot HOST:PORT is required")
    try:
        config = config_from_args(args)
        faults = LinkFaults(args.link_loss, args.link_dup, args.link_reorder, args.seed)
        if args.link_timeout is None:
            args.link_timeout = 0.5 if args.speed is not None else 5.0
        if not (args.duration > 0 and args.retransmit_ms > 0 and args.link_timeout > 0):
            raise ValueError("--duration, --retransmit-ms and --link-timeout must be > 0")
        if not args.startup_timeout >= 0:
            raise ValueError(f"--startup-timeout must be >= 0, got {args.startup_timeout}")
        if args.speed is not None and not args.speed > 0:
            raise ValueError(f"--speed must be > 0, got {args.speed}")
    except ValueError as e:
        print(f"sitl-plant: error: {e}", file=sys.stderr)
        return ExitCode.USAGE
    try:
        key = link_guard(args)
    except (OSError, ValueError) as e:
        print(f"sitl-plant: error: {e}", file=sys.stderr)
        return ExitCode.USAGE
    except _ParentGone:
        return ExitCode.INTERRUPTED
    opts = RunOptions(duration_s=args.duration, autopilot_addr=args.autopilot,
                      bind_addr=args.bind, speed=args.speed,
                      retransmit_s=args.retransmit_ms / 1000.0, link_timeout_s=args.link_timeout,
                      sysid=args.sysid, out_dir=args.out, faults=faults,
                      spin=not args.no_spin, signing_key=key,
                      startup_timeout_s=args.startup_timeout or math.inf)
    return run(config, opts)


if __name__ == "__main__":
    _code = main()
    STOP.ignore_from_now()  # done: a late signal must not kill it in Python's finalisation
    sys.exit(_code)
