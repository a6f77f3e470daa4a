"""Campaign throughput: flights per hour of 708 s paper flights at 100 Hz through `gcs campaign`'s
path (local process pool on all cores, JSONL store per flight), plus a cProfile of one flight.

    .venv/bin/python benchmarks/campaign.py [--flights 16] [--repeats 3] [--jobs N] \
        [--realistic] [--json benchmarks/results/campaign.json]

Prints a table and the profile's top functions and writes JSON with ``flights_per_hour`` (the
best of the repeats: the least disturbed by other jobs), the median of the repeats and a
CPU-bound figure (jobs x 3600 s / the workers' CPU seconds per flight); goal >= 20,000
paper flights/hour on 2 cores (issue 14). ``--realistic``: realistic head seas at level 5
with the preset's 40 deg footprint radar (goal >= 10,000). The load average before and
after each repeat is recorded: on a machine that other jobs share, wall-clock figures vary
by a factor of several.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import platform
import pstats
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from autopilot.reference import PaperScenario
from gcs_tools.experiments import CampaignSpec, Scenario, fly_all, grid_rows, local_pool
from gcs_tools.flight import FlightSpec, fly

GOAL_FLIGHTS_PER_HOUR = 20000.0
GOAL_REALISTIC_FLIGHTS_PER_HOUR = 10000.0


def profile_one_flight(top: int) -> tuple[float, list[dict[str, Any]]]:
    """cProfile of one paper flight (ndoab, level 7): wall time, top functions by tottime."""
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.runcall(fly, FlightSpec())
    wall = time.perf_counter() - t0
    st = pstats.Stats(prof)
    rows = []
    entries: dict[Any, Any] = st.stats  # type: ignore[attr-defined]
    for (filename, line, func), (cc, nc, tt, ct, _) in sorted(
            entries.items(), key=lambda kv: kv[1][2], reverse=True)[:top]:
        short = filename.split("site-packages/")[-1].replace(str(Path.cwd()) + "/", "")
        rows.append({"function": f"{short}:{line}({func})", "ncalls": nc, "primitive": cc,
                     "tottime_s": tt, "cumtime_s": ct})
    return wall, rows


def measure(spec: CampaignSpec, jobs: int) -> dict[str, Any]:
    """One campaign of ``spec`` on a fresh local pool: wall time, CPU time of the workers."""
    load_before = os.getloadavg()
    cpu0 = os.times()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run = fly_all(spec, Path(tmp), lambda: local_pool(jobs), stream=io.StringIO())
        elapsed = time.perf_counter() - t0
        rows = grid_rows(spec, Path(tmp))
    cpu1 = os.times()  # the pool's workers are joined (reaped): their CPU time is counted
    n = len(rows)
    assert run.flown == n == spec.n_flights and all(r["outcome"] == "completed" for r in rows)
    cpu = (cpu1.children_user - cpu0.children_user) + (cpu1.children_system
                                                       - cpu0.children_system)
    walls = [r["wall_time_s"] for r in rows]
    return {"flights_per_hour": 3600.0 * n / elapsed, "elapsed_s": elapsed,
            "flight_wall_s_median": statistics.median(walls), "flight_wall_s_min": min(walls),
            "flight_wall_s_max": max(walls), "cpu_s_per_flight": cpu / n,
            "cpu_bound_flights_per_hour": 3600.0 * jobs * n / cpu,
            "loadavg_before": load_before, "loadavg_after": os.getloadavg()}


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    ap.add_argument("--flights", type=int, default=16)
    ap.add_argument("--jobs", type=int, default=None, help="default: os.cpu_count()")
    ap.add_argument("--repeats", type=int, default=3,
                    help="campaigns to run; flights_per_hour is the best (least disturbed)")
    ap.add_argument("--top", type=int, default=15, help="profile rows to show")
    ap.add_argument("--realistic", action="store_true",
                    help="realistic head seas, level 5, 40 deg footprint (default: the paper's)")
    ap.add_argument("--json", type=Path, default=Path("benchmarks/results/campaign.json"))
    args = ap.parse_args()
    jobs = args.jobs or os.cpu_count() or 1
    level, condition = (5, ("realistic", "head")) if args.realistic else (7, ("paper", "fixed"))
    goal = GOAL_REALISTIC_FLIGHTS_PER_HOUR if args.realistic else GOAL_FLIGHTS_PER_HOUR
    spec = CampaignSpec(controllers=("ndoab",), sea_levels=(level,), conditions=(condition,),
                        seeds=tuple(range(args.flights)),
                        scenarios=(Scenario(profile=PaperScenario(duration_s=708.0)),))
    repeats = [measure(spec, jobs) for _ in range(args.repeats)]
    best = max(repeats, key=lambda r: r["flights_per_hour"])
    cpu_fph = min(r["cpu_bound_flights_per_hour"] for r in repeats)
    profile_wall, top = profile_one_flight(args.top)
    result = {
        "flights_per_hour": best["flights_per_hour"],
        "flights_per_hour_median_of_repeats": statistics.median(
            r["flights_per_hour"] for r in repeats),
        "cpu_bound_flights_per_hour": cpu_fph,
        "goal_flights_per_hour": goal, "flights": args.flights, "jobs": jobs,
        "repeats": repeats,
        "scenario": (f"{condition[0]} preset, {condition[1]} encounter, sea level {level}, "
                     "ndoab, 708 s at 100 Hz"),
        "cpu_count": os.cpu_count(), "python": platform.python_version(),
        "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "profiled_flight_wall_s": profile_wall, "profile_top_tottime": top,
    }
    print(f"{args.flights} flights per repeat on {jobs} processes; flights/hour = flights / "
          "campaign wall time (pool start, flights, store)\n")
    print("| repeat | flights/hour | wall s | flight wall s median (min - max) | "
          "worker CPU s per flight | load avg before (1/5/15 min) | load avg after |")
    print("|---:|---:|---:|---|---:|---|---|")
    for i, r in enumerate(repeats, start=1):
        print(f"| {i} | {r['flights_per_hour']:,.0f} | {r['elapsed_s']:.1f} | "
              f"{r['flight_wall_s_median']:.2f} ({r['flight_wall_s_min']:.2f} - "
              f"{r['flight_wall_s_max']:.2f}) | {r['cpu_s_per_flight']:.2f} | "
              f"{' / '.join(f'{x:.2f}' for x in r['loadavg_before'])} | "
              f"{' / '.join(f'{x:.2f}' for x in r['loadavg_after'])} |")
    print(f"\nflights/hour: best {best['flights_per_hour']:,.0f}, median "
          f"{result['flights_per_hour_median_of_repeats']:,.0f} (goal "
          f"{goal:,.0f}); if every process had a core to itself "
          f"({jobs} x 3600 s / worker CPU s per flight): {cpu_fph:,.0f}")
    print(f"one flight under cProfile: {profile_wall:.2f} s")
    print(f"\ncProfile of one flight, top {args.top} by own time:\n")
    print("| function | calls | own s | cumulative s |\n|---|---:|---:|---:|")
    for r in top:
        print(f"| `{r['function']}` | {r['ncalls']} | {r['tottime_s']:.3f} | "
              f"{r['cumtime_s']:.3f} |")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=1) + "\n")
    print(f"\nwrote {args.json}")


if __name__ == "__main__":
    main()
