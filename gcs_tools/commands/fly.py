"""`gcs fly`: one flight in-process (no sockets), printing its summary."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from autopilot.failsafes import FAILSAFES_ON
from autopilot.params import ParamSet
from autopilot.reference import PaperScenario
from gcs_tools.commands.options import add_sea_options, height_mode_params
from gcs_tools.flight import FlightSpec, fly
from gcs_tools.sitl.settings import param_overrides
from seaskim.outcomes import ExitCode, Outcome
from sitl_plant.faults import add_fault_options
from sitl_plant.honest import add_honest_options, resolve_encounter
from sitl_plant.preview import add_preview_options
from sitl_plant.sensor_options import add_sensor_options, sensor_settings


def register(sub: Any) -> None:
    p = sub.add_parser("fly", help="fly one scenario in-process and print its summary",
                       description="Fly the paper scenario in one process (plant and controller "
                                   "joined in memory through the wire's rounding).")
    add_sea_options(p)
    add_sensor_options(p)
    add_honest_options(p)
    add_fault_options(p)
    add_preview_options(p)
    add_param_options(p)
    p.add_argument("--json", type=Path, help="write the summary as JSON here")
    p.set_defaults(func=run)


def add_param_options(p: argparse.ArgumentParser) -> None:
    """``--param`` and ``--failsafes`` (what :func:`spec_from_args` reads), for the commands
    that fly in-process."""
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="autopilot parameter override (repeatable; docs/parameters.md)")
    p.add_argument("--failsafes", action="store_true",
                   help="arm the sensor failsafes (FS_RADAR_ENABLE=1: docs/failsafes.md; "
                        "the envelope protection is --param FS_ENVL_ENABLE=1); --param "
                        "overrides them")


def spec_from_args(args: argparse.Namespace) -> FlightSpec:
    resolve_encounter(args)  # idempotent: main() has resolved it already
    sensors = sensor_settings(args, args.preset)
    return FlightSpec(controller=args.controller, sea_level=args.sea_state, preset=args.preset,
                      encounter=args.encounter, seed=args.seed,
                      scenario=PaperScenario(duration_s=args.duration),
                      physics_rate_hz=args.physics_rate,
                      params=tuple(_params(args).items())).with_sensors(sensors).with_honest(
        args).with_faults(args).with_preview(args)


def _params(args: argparse.Namespace) -> dict[str, float]:
    """The overrides of --height-mode, --failsafes and --param (checked: ValueError)."""
    params = height_mode_params(args) | (dict(FAILSAFES_ON) if args.failsafes else {})
    params |= param_overrides(args.param)
    ParamSet(params)
    return params


def run(args: argparse.Namespace) -> int:
    try:
        spec = spec_from_args(args)
        spec.plant_config()  # the plant's own checks (a wind it cannot fly into, ...)
    except ValueError as e:
        print(f"gcs fly: error: {e}", file=sys.stderr)
        return ExitCode.USAGE
    result = fly(spec)
    m = result.summary()  # the metrics and what --json adds
    print(f"flight {spec.key()}: {m['outcome']} after {m['sim_time_s']:.1f} s "
          f"({result.wall_time_s:.2f} s wall, {m['sim_time_s'] / result.wall_time_s:.0f}x "
          "real time)")
    print(f"  accuracy (3 % band) {100 * m['accuracy']:.2f} %   RMSE {m['rmse_m']:.4f} m   "
          f"max |h - h_d| {m['max_error_m']:.4f} m")
    print(f"  thrust saturated {100 * m['thrust_saturated_frac']:.2f} % of the time, "
          f"elevator {100 * m['elevator_saturated_frac']:.2f} %")
    print(f"  level flight would score RMSE {m['level_flight_rmse_m']:.4f} m; min clearance "
          f"{m['min_clearance_m']:.2f} m ({100 * m['below_clearance_frac']:.2f} % below "
          f"H_MIN); outside the envelope {100 * m['envelope_excursion_frac']:.2f} %")
    if m["failsafe_events"]:
        print(f"  failsafe: {m['failsafe_events']} time(s), first at "
              f"{m['failsafe_first_s']:.2f} s ({m['failsafe_kinds'].replace(';', ', ')}); "
              f"after the descent at most {m['cmd_error_max_m']:.2f} m from the height "
              "commanded (the failsafe's climb included)")
    if m["radar_rejected"]:
        print(f"  radar: {m['radar_rejected']} return(s) judged unhealthy, the first at "
              f"{m['radar_rejected_first_s']:.2f} s")
    for f in result.faults:
        when = ("never active" if f["first_s"] is None
                else f"active {f['first_s']:.2f}-{f['last_s']:.2f} s")
        value = "" if f["value"] is None else f" {f['value']:g} {f['unit']}"
        print(f"  fault {f['kind']}{value}: {when}"
              + (f" (random onset {f['at_s']:.2f} s)" if f["random_onset"] else ""))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(m, indent=2))
    return ExitCode.OK if m["outcome"] == Outcome.COMPLETED else ExitCode.FAILED
