"""Campaign throughput: flights per hour of 708 s paper flights at 100 Hz through `gcs campaign`'s
path (local process pool on all cores, JSONL store per flight), plus a cProfile of one flight.

    .venv/bin/python benchmarks/campaign.py [--flights 8] [--jobs N] \
        [--json benchmarks/results/campaign.json]

Prints a table and the profile's top functions and writes JSON with ``flights_per_hour``;
goal >= 5,000 flights/hour on 2 cores. The load average before and after is recorded: the
figure means little on a machine that other jobs share.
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
from gcs_tools.campaign import CampaignSpec, Scenario, fly_all, grid_rows, local_pool
from gcs_tools.flight import FlightSpec, fly

GOAL_FLIGHTS_PER_HOUR = 5000.0


def profile_one_flight(top: int) -> tuple[float, list[dict[str, Any]], str]:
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
    text = io.StringIO()
    pstats.Stats(prof, stream=text).sort_stats("tottime").print_stats(top)
    return wall, rows, text.getvalue()


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    ap.add_argument("--flights", type=int, default=8)
    ap.add_argument("--jobs", type=int, default=None, help="default: os.cpu_count()")
    ap.add_argument("--top", type=int, default=15, help="profile rows to show")
    ap.add_argument("--json", type=Path, default=Path("benchmarks/results/campaign.json"))
    args = ap.parse_args()
    jobs = args.jobs or os.cpu_count() or 1
    spec = CampaignSpec(controllers=("ndoab",), sea_levels=(7,), seeds=tuple(range(args.flights)),
                        scenarios=(Scenario(profile=PaperScenario(duration_s=708.0)),))
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run = fly_all(spec, Path(tmp), lambda: local_pool(jobs), stream=io.StringIO())
        elapsed = time.perf_counter() - t0
        rows = grid_rows(spec, Path(tmp))
    load_after = os.getloadavg()
    assert run.flown == args.flights and all(r["outcome"] == "completed" for r in rows)
    walls = [r["wall_time_s"] for r in rows]
    fph = 3600.0 * args.flights / elapsed
    per_flight = statistics.median(walls)
    profile_wall, top, text = profile_one_flight(args.top)
    result = {
        "flights_per_hour": fph, "goal_flights_per_hour": GOAL_FLIGHTS_PER_HOUR,
        "flights": args.flights, "jobs": jobs, "elapsed_s": elapsed,
        "flight_wall_s_median": per_flight, "flight_wall_s_min": min(walls),
        "flight_wall_s_max": max(walls), "ideal_flights_per_hour": 3600.0 * jobs / per_flight,
        "scenario": "paper preset, fixed encounter, sea level 7, ndoab, 708 s at 100 Hz",
        "loadavg_before": load_before, "loadavg_after": load_after,
        "cpu_count": os.cpu_count(), "python": platform.python_version(),
        "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "profiled_flight_wall_s": profile_wall, "profile_top_tottime": top,
    }
    print("| metric | value |\n|---|---|")
    print(f"| flights/hour ({args.flights} flights, {jobs} processes) | {fph:,.0f} "
          f"(goal {GOAL_FLIGHTS_PER_HOUR:,.0f}) |")
    print(f"| campaign wall time | {elapsed:.1f} s |")
    print(f"| one flight's wall time, median (min - max) | {per_flight:.2f} s "
          f"({min(walls):.2f} - {max(walls):.2f}) |")
    print(f"| flights/hour if every process flew at that median | "
          f"{result['ideal_flights_per_hour']:,.0f} |")
    print(f"| load average (1, 5, 15 min) before | {', '.join(f'{x:.2f}' for x in load_before)} |")
    print(f"| load average after | {', '.join(f'{x:.2f}' for x in load_after)} |")
    print(f"| one flight under cProfile | {profile_wall:.2f} s |")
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
