"""`gcs safe-height`: the lowest hold height at which N flights all keep a margin above the
sea (gcs_tools.experiments.safe_height)."""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from gcs_tools.commands.fly import add_param_options, spec_from_args
from gcs_tools.commands.options import add_sea_options
from gcs_tools.experiments.safe_height import (
    RELIABILITY_FLIGHTS,
    HeightTrial,
    lowest_safe_height,
)
from seaskim.outcomes import ExitCode
from sitl_plant.honest import add_honest_options
from sitl_plant.preview import add_preview_options
from sitl_plant.sensor_options import add_sensor_options


def register(sub: Any) -> None:
    p = sub.add_parser(
        "safe-height", help="the lowest safe hold height for a configuration",
        description="The lowest hold height, on a grid, at which none of --flights seeded "
                    "flights comes closer than --margin to the local sea surface (or ends "
                    "otherwise than completed). 59 flights with no failure show 95 %% "
                    "reliability at 95 %% confidence (Hanson and Beard, NASA/TP-2010-216447). "
                    "Bisection on the grid; a height fails at its first bad flight. In "
                    "clearance mode the hold height is H_MIN (h_cmd = H_MIN).")
    add_sea_options(p)
    add_sensor_options(p)
    add_honest_options(p)
    add_preview_options(p)
    add_param_options(p)
    p.add_argument("--flights", type=int, default=RELIABILITY_FLIGHTS, metavar="N",
                   help=f"flights per height, seeds --seed .. --seed + N - 1 (default "
                        f"{RELIABILITY_FLIGHTS})")
    p.add_argument("--margin", type=float, default=1.0, metavar="M",
                   help="the closest a flight may come to the surface (m; default 1)")
    p.add_argument("--low", type=float, default=1.0, metavar="M",
                   help="the grid's lowest height (m; default 1)")
    p.add_argument("--top", type=float, default=40.0, metavar="M",
                   help="the grid's highest height (m; default 40)")
    p.add_argument("--step", type=float, default=0.5, metavar="M",
                   help="the grid's step (m; default 0.5)")
    p.add_argument("--jobs", type=int, default=2, help="flights at a time (default 2)")
    p.add_argument("--json", type=Path, help="write every height tried and the result here")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    try:
        spec = spec_from_args(args)
        spec.plant_config()
        if not (args.flights >= 1 and args.margin >= 0 and 0 < args.low < args.top
                and args.step > 0 and args.jobs >= 1):
            raise ValueError("need --flights >= 1, --margin >= 0, 0 < --low < --top, "
                             "--step > 0 and --jobs >= 1")
    except ValueError as e:
        print(f"gcs safe-height: error: {e}", file=sys.stderr)
        return ExitCode.USAGE
    seeds = list(range(args.seed, args.seed + args.flights))

    def show(t: HeightTrial) -> None:
        verdict = "safe" if t.passed else "NOT safe"
        print(f"  {t.height_m:5.1f} m: {verdict} ({t.flights} flights; closest "
              f"{t.worst_clearance_m:.2f} m, seed {t.worst_seed}, {t.worst_outcome})",
              flush=True)

    print(f"gcs safe-height {spec.key()} ({spec.param_set()['HGT_MODE']:.0f}: "
          f"{args.height_mode} mode): {args.flights} flights a height, margin "
          f"{args.margin:g} m", flush=True)
    with ProcessPoolExecutor(max(1, args.jobs)) as pool:
        result = lowest_safe_height(spec, seeds, args.low, args.top, args.step, args.margin,
                                    pool, args.jobs, show)
    if result.lowest_m is None:
        print(f"no safe height up to {args.top:g} m")
    else:
        setting = result.setting
        why = (f"; {setting.height_m:g} m is not (seed {setting.worst_seed}: "
               f"{setting.worst_clearance_m:.2f} m, {setting.worst_outcome})"
               if setting is not None else "")
        print(f"lowest safe height {result.lowest_m:g} m{why}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({
            "key": spec.key(), "height_mode": args.height_mode, "flights": args.flights,
            "margin_m": args.margin, "lowest_m": result.lowest_m,
            "trials": [t.__dict__ for t in result.trials]}, indent=2, default=str))
    return ExitCode.OK if result.lowest_m is not None else ExitCode.FAILED
