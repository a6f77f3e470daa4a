"""Issue 23 item 4: how ``ndoab-preview``'s score depends on the forward-looking sensor (its
range, noise, rate, dropouts and shadowing), beside ``tecs`` and ``ndoab-lift`` in the same
cells.

    .venv/bin/python scripts/preview_sensitivity.py [--seeds 8] [--level 5]
        [--headings 180 0] [--jobs 2] [--json docs/results/preview-sensitivity.json]

Each flight is the study's (scripts/preview_study.py): the realistic preset with everything
on, ``--preview``, the paper scenario (708 s), seeds 0..N-1. The sensor settings vary one at
a time from the defaults (sitl_plant.preview.PreviewParams: 40 samples 10-100 m ahead, 5 Hz,
3 cm noise, 10 % dropouts). Prints a markdown table: completed flights, median rmse_m, the
median of the level-flight baseline and their ratio.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

from gcs_tools.flight import FlightSpec, fly
from sitl_plant.preview import PreviewParams

BASE = PreviewParams()
CASES: dict[str, tuple[str, PreviewParams]] = {
    "defaults": ("ndoab-preview", BASE),
    "range 50 m": ("ndoab-preview", replace(BASE, range_max_m=50.0, points=18)),
    "range 150 m": ("ndoab-preview", replace(BASE, range_max_m=150.0, points=56)),
    "noise 0.1 m": ("ndoab-preview", replace(BASE, noise_std_m=0.1)),
    "noise 0.3 m": ("ndoab-preview", replace(BASE, noise_std_m=0.3)),
    "rate 2 Hz": ("ndoab-preview", replace(BASE, rate_hz=2.0)),
    "rate 10 Hz": ("ndoab-preview", replace(BASE, rate_hz=10.0)),
    "dropout 0 %": ("ndoab-preview", replace(BASE, dropout_prob=0.0)),
    "dropout 30 %": ("ndoab-preview", replace(BASE, dropout_prob=0.3)),
    "no shadowing": ("ndoab-preview", replace(BASE, shadowing=False)),
    "ndoab-lift (no preview)": ("ndoab-lift", BASE),
    "tecs (no preview)": ("tecs", BASE),
}
"""Case -> (law, sensor). 50 m keeps the default spacing (2.3 m); 150 m has the message's
largest scan, 56 points (2.5 m apart). The laws without a preview fly the same plant and
sensor and ignore its scans."""


def one(a: tuple[str, int, float, int]) -> dict[str, Any]:
    case, level, heading, seed = a
    law, sensor = CASES[case]
    spec = FlightSpec(controller=law, preset="realistic", sea_level=level,
                      encounter="head" if heading > 90.0 else "following", seed=seed,
                      honest=(("heading_deg", heading),), preview=sensor)
    m = fly(spec).metrics()
    return {"case": case, "law": law, "level": level, "heading_deg": heading, "seed": seed,
            "outcome": str(m["outcome"]), "rmse_m": m["rmse_m"],
            "level_flight_rmse_m": m["level_flight_rmse_m"],
            "min_clearance_m": m["min_clearance_m"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--level", type=int, default=5)
    ap.add_argument("--headings", type=float, nargs="+", default=[180.0, 0.0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    jobs = [(c, args.level, hd, sd) for hd in args.headings for c in CASES
            for sd in range(args.seeds)]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    print("| heading (deg) | case | completed | median rmse_m | median level_flight_rmse_m "
          "| ratio |")
    print("|---|---|---|---|---|---|")
    for hd in args.headings:
        for c in CASES:
            sel = [r for r in rows if r["case"] == c and r["heading_deg"] == hd]
            done = sum(r["outcome"] == "completed" for r in sel)
            rm = statistics.median(r["rmse_m"] for r in sel)
            lf = statistics.median(r["level_flight_rmse_m"] for r in sel
                                   if math.isfinite(r["level_flight_rmse_m"] or math.nan))
            print(f"| {hd:g} | {c} | {done}/{len(sel)} | {rm:.3f} | {lf:.3f} | "
                  f"{rm / lf:.2f} |")


if __name__ == "__main__":
    main()
