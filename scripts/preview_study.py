"""Issue 23 item 4: ``ndoab-preview`` against ``ndoab-lift`` and the level-flight baseline on
the realistic preset with everything on (the honest plant) and ``--preview``.

    .venv/bin/python scripts/preview_study.py [--seeds 8] [--levels 5] [--headings 180 0]
        [--jobs 2] [--json docs/results/preview-study.json]

Each flight is the paper scenario (708 s: cruise, descent, hold at 15 m), the metrics over
the whole flight as ``gcs fly`` reports them. Prints a markdown table of medians.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from gcs_tools.flight import FlightSpec, fly
from sitl_plant.preview import PreviewParams

LAWS = ("ndoab-preview", "ndoab-lift")


def one(a: tuple[str, int, float, int]) -> dict[str, Any]:
    law, level, heading, seed = a
    spec = FlightSpec(controller=law, preset="realistic", sea_level=level,
                      encounter="head" if heading > 90.0 else "following", seed=seed,
                      honest=(("heading_deg", heading),), preview=PreviewParams())
    r = fly(spec)
    m = r.metrics()
    keep = ("outcome", "rmse_m", "level_flight_rmse_m", "min_clearance_m",
            "envelope_excursion_frac", "elevator_saturated_frac", "elevator_rate_rms_deg_s",
            "load_factor_rms", "sim_time_s", "wall_time_s")
    return {"law": law, "level": level, "heading_deg": heading, "seed": seed,
            **{k: m[k] for k in keep if k in m}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--levels", type=int, nargs="+", default=[5])
    ap.add_argument("--headings", type=float, nargs="+", default=[180.0, 0.0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    jobs = [(law, lv, hd, sd) for lv in args.levels for hd in args.headings for law in LAWS
            for sd in range(args.seeds)]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    print("| level | heading (deg) | law | completed | median rmse_m | median level_flight_rmse_m "
          "| ratio of medians | per-seed rmse_m |")
    print("|---|---|---|---|---|---|---|---|")
    for lv in args.levels:
        for hd in args.headings:
            for law in LAWS:
                sel = [r for r in rows if r["law"] == law and r["level"] == lv
                       and r["heading_deg"] == hd]
                done = sum(r["outcome"] == "completed" for r in sel)
                rm = statistics.median(r["rmse_m"] for r in sel)
                lf = statistics.median(r["level_flight_rmse_m"] for r in sel  # a stalled
                                       if math.isfinite(r["level_flight_rmse_m"] or math.nan))
                print(f"| {lv} | {hd:g} | {law} | {done}/{len(sel)} | {rm:.3f} | {lf:.3f} | "
                      f"{rm / lf:.2f} | " + " ".join(f"{r['rmse_m']:.2f}" for r in sel) + " |")


if __name__ == "__main__":
    main()
