"""``gcs campaign``: the command line over :mod:`gcs_tools.experiments.campaign` (fly what is
missing from the store, then the table, summary and plots)."""

from __future__ import annotations

import argparse
import os
import sys
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from autopilot.params import CONTROLLERS, HEIGHT_MODES
from gcs_tools.experiments.campaign import fly_all, grid_rows, report
from gcs_tools.experiments.campaign_spec import CampaignSpec, spec_from_mapping, spec_to_toml
from gcs_tools.experiments.grid import make_executor
from gcs_tools.experiments.provenance import code_revision
from gcs_tools.terminal import command_line
from seaskim.outcomes import ExitCode
from sitl_plant.waves import ENCOUNTERS, PRESETS


def register(sub: Any) -> None:
    """Add the ``campaign`` sub-command to the gcs parser."""
    p = sub.add_parser(
        "campaign", help="fly a grid of flights in parallel (local pool or Dask), resumable",
        description="Fly every (sea level, preset/encounter, controller, height mode, seed, "
                    "scenario) of a "
                    "grid with the in-process flight, on a local process pool or a Dask "
                    "cluster. Each finished flight is stored at once in DIR/flights.jsonl, "
                    "so a rerun with the same DIR continues where it stopped. Writes "
                    "flights.parquet/.csv, summary.md/.json and RMSE box plots.")
    p.add_argument("spec", type=Path, nargs="?", metavar="SPEC.toml",
                   help="campaign spec (TOML; see docs/campaign.md); flags below override it")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="results folder (default: runs/campaign-<SPEC name>)")
    p.add_argument("--executor", choices=("local", "dask"), default="local",
                   help="local: a process pool on this machine; dask: see --dask "
                        "(default: local)")
    p.add_argument("--dask", default=None, metavar="local|tcp://HOST:PORT",
                   help="Dask: 'local' starts a LocalCluster, an address uses that scheduler "
                        "(implies --executor dask)")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="local pool / LocalCluster workers (default: all cores)")
    g = p.add_argument_group("grid (overrides the spec file)")
    g.add_argument("--sea-states", type=int, nargs="+", metavar="N", choices=range(1, 9))
    g.add_argument("--presets", nargs="+", choices=PRESETS, metavar="P")
    g.add_argument("--encounters", nargs="+", choices=ENCOUNTERS, metavar="E")
    g.add_argument("--conditions", nargs="+", metavar="PRESET:ENCOUNTER",
                   help="preset/encounter pairs instead of presets x encounters, e.g. "
                        "paper:fixed realistic:head")
    g.add_argument("--controllers", nargs="+", choices=CONTROLLERS, metavar="NAME")
    g.add_argument("--height-modes", nargs="+", choices=HEIGHT_MODES, metavar="MODE",
                   help="HGT_MODE of every controller's flights: follow | mean | clearance "
                        "(default: the spec's, else follow)")
    g.add_argument("--seeds", type=int, nargs="+", metavar="N",
                   help="one number N: seeds 0..N-1; several: those seeds")
    s = p.add_argument_group("scenario (overrides every scenario of the spec file)")
    s.add_argument("--duration", type=float, metavar="S", help="flight duration (s)")
    s.add_argument("--initial-height", type=float, metavar="M", help="start height (m)")
    s.add_argument("--final-height", type=float, metavar="M", help="height after descent (m)")
    s.add_argument("--cruise-time", type=float, metavar="S", help="cruise before descent (s)")
    s.add_argument("--descent-time", type=float, metavar="S", help="descent duration (s)")
    s.add_argument("--cruise-speed", type=float, metavar="M_S", help="airspeed (m/s)")
    s.add_argument("--physics-rate", type=float, metavar="HZ", help="RK4 rate (Hz)")
    p.add_argument("--series", type=int, nargs="?", const=1, default=0, metavar="EVERY",
                   help="also store series/KEY.npz (every EVERY-th frame, default 1)")
    p.add_argument("--retry-errors", action="store_true",
                   help="fly again the stored flights that raised")
    p.add_argument("--no-report", action="store_true",
                   help="only fly and store; no table, summary or plots")
    p.set_defaults(func=run)


_SCENARIO_FLAGS = {"duration": "duration_s", "initial_height": "initial_h_m",
                   "final_height": "final_h_m", "cruise_time": "cruise_s",
                   "descent_time": "descent_s"}
_FLIGHT_FLAGS = {"cruise_speed": "cruise_speed_m_s", "physics_rate": "physics_rate_hz"}


def spec_from_args(args: argparse.Namespace) -> CampaignSpec:
    """The spec file (if any) with the command-line flags applied over it."""
    doc: dict[str, Any] = {}
    if args.spec is not None:
        with args.spec.open("rb") as fh:
            doc = tomllib.load(fh)
    grid = dict(doc.get("grid", {}))
    if args.sea_states:
        grid["sea_states"] = args.sea_states
    if args.controllers:
        grid["controllers"] = args.controllers
    if args.height_modes:
        grid["height_modes"] = args.height_modes
    if args.seeds:
        grid["seeds"] = args.seeds[0] if len(args.seeds) == 1 else args.seeds
    if args.conditions:
        pairs = [c.split(":") for c in args.conditions]
        if any(len(p) != 2 for p in pairs):
            raise ValueError("--conditions takes PRESET:ENCOUNTER pairs")
        grid.pop("presets", None)
        grid.pop("encounters", None)
        grid["conditions"] = [{"preset": p, "encounter": e} for p, e in pairs]
    elif args.presets or args.encounters:
        grid.pop("conditions", None)
        if args.presets:
            grid["presets"] = args.presets
        if args.encounters:
            grid["encounters"] = args.encounters
    scen = doc.get("scenario", [])
    scen = [dict(scen)] if isinstance(scen, Mapping) else [dict(t) for t in scen]
    overrides = {key: getattr(args, flag) for flag, key in (_SCENARIO_FLAGS | _FLIGHT_FLAGS)
                 .items() if getattr(args, flag) is not None}
    if overrides:
        scen = [t | overrides for t in scen] or [overrides]
    rest = {k: v for k, v in doc.items() if k not in ("grid", "scenario")}  # refused there
    return spec_from_mapping(rest | {"grid": grid} | ({"scenario": scen} if scen else {}))


def run(args: argparse.Namespace) -> int:
    """Fly what is missing, then write the table, summary and plots."""
    try:
        spec = spec_from_args(args)
    except (ValueError, KeyError, TypeError, tomllib.TOMLDecodeError, OSError) as exc:
        print(f"campaign: bad spec: {exc}", file=sys.stderr)
        return ExitCode.USAGE
    out = args.out or Path("runs") / ("campaign-" + (args.spec.stem if args.spec else "cli"))
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / "campaign.toml").write_text(spec_to_toml(spec))
    except OSError as e:  # not a folder, read-only, full: before any flight
        print(f"campaign: error: cannot write to --out {out}: {e.strerror or e}",
              file=sys.stderr)
        return ExitCode.WRITE_FAILED
    command = command_line("campaign",
                           f"gcs campaign (called from Python; spec in {out / 'campaign.toml'})")
    revision = code_revision()
    executor = make_executor(args.executor, args.dask, args.jobs)
    where = (f"dask {args.dask or 'local'}" if args.executor == "dask" or args.dask
             else f"local pool of {args.jobs or os.cpu_count()} processes")
    print(f"campaign: {spec.n_flights} flights into {out} on {where}", file=sys.stderr)
    done = fly_all(spec, out, executor, series_every=args.series,
                   retry_errors=args.retry_errors, revision=revision)
    print(f"campaign: {done.flown} flown this session ({done.errors} raised), {done.skipped} "
          f"already stored, {len(done.lost)} lost to worker failures, {done.elapsed_s:.1f} s",
          file=sys.stderr)
    if not args.no_report:
        rows, _, md = report(spec, out, command, revision, done.elapsed_s)
        print(md)
        print(f"wrote {out / 'summary.md'}, flights.csv/.parquet and box plots in {out}",
              file=sys.stderr)
    stored = len(grid_rows(spec, out))
    if stored < spec.n_flights:
        print(f"campaign: {spec.n_flights - stored} flights missing; rerun to resume",
              file=sys.stderr)
        return ExitCode.FAILED
    return ExitCode.OK
