"""The NDO's paired effect on the honest plant (issue 22 item 2): ndoab-lift and bs-lift on
the same gains (ndoab-lift's for the honest plant), follow mode, each disturbance source on
alone, paired by seed, for every level and heading asked for. Prints the table of
docs/honest-seas.md and writes every flight and cell to ``--json``.

    .venv/bin/python scripts/ndo_effect.py [--levels 4 5 6 7] [--headings 180 135 90 45 0]
        [--seeds 16] [--duration 300] [--jobs 2] [--json docs/honest-seas/ndo-effect.json]

A cell's CI is the distribution-free 95 % interval of the median of the paired differences
(order statistics, gcs_tools.experiments.stats.median_ci_ranks); "NDO better" counts the
pairs whose difference is negative. A pair needs both flights completed.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from autopilot.reference import PaperScenario
from gcs_tools.experiments.stats import median_ci_ranks
from gcs_tools.flight import FlightSpec, fly
from gcs_tools.flight.honest_gains import HONEST_GAINS
from sitl_plant.honest import THRUST_MAX_N, bales_wind_m_s

GAINS = tuple(HONEST_GAINS["ndoab-lift"].items())
LAWS = ("ndoab-lift", "bs-lift")
CONDITIONS = ("waves alone (ideal plant)", "+ dispersion 10 %", "+ wind and Dryden gusts",
              "everything on")
"""Each disturbance on alone over the waves (the ideal plant), then all of them."""
ENGINE = (("thrust_max_n", THRUST_MAX_N),)
"""The airframe's engine limit, kept in every condition: it is the aircraft, not a
disturbance, and the autopilot is told it (THR_MAX). Without it the ideal plant's engine is
the paper's 800 N, and the envelope protection's full thrust flies the airframe into the sea
in gusts (paper-notes 50)."""


def overrides(cond: str, level: int) -> tuple[bool, tuple[tuple[str, Any], ...]]:
    """(ideal plant, the honest plant's settings over it) of a condition at a level."""
    if cond == CONDITIONS[0]:
        return True, ENGINE
    if cond == CONDITIONS[1]:
        return True, (*ENGINE, ("dispersion", 0.1))
    if cond == CONDITIONS[2]:
        return True, (*ENGINE, ("wind_u19_5_m_s", bales_wind_m_s(level)),
                      ("turbulence", "dryden"))
    return False, ()


def one(job: tuple[str, str, int, float, int, float]) -> dict[str, Any]:
    """One flight: its condition, law, cell, seed, outcome and rmse_m."""
    cond, law, level, heading, seed, duration = job
    ideal, over = overrides(cond, level)
    spec = FlightSpec(controller=law, preset="realistic", sea_level=level, encounter="head",
                      seed=seed, honest=(*over, ("heading_deg", heading)), ideal_plant=ideal,
                      params=GAINS, scenario=PaperScenario(duration_s=duration))
    try:
        m = fly(spec).metrics()
    except ValueError as exc:  # no headway: refused before the flight
        return {"condition": cond, "law": law, "level": level, "heading_deg": heading,
                "seed": seed, "outcome": "refused", "rmse_m": None, "why": str(exc)}
    return {"condition": cond, "law": law, "level": level, "heading_deg": heading,
            "seed": seed, "outcome": m["outcome"], "rmse_m": float(m["rmse_m"])}


def cell(flights: list[dict[str, Any]]) -> dict[str, Any]:
    """The paired statistics of one (condition, level, heading)."""
    by = {law: {f["seed"]: f["rmse_m"] for f in flights
                if f["law"] == law and f["outcome"] == "completed"} for law in LAWS}
    both = sorted(set(by[LAWS[0]]) & set(by[LAWS[1]]))
    out: dict[str, Any] = {"pairs": len(both), "flights": len(flights)}
    if not both:
        return out
    d = np.sort([by[LAWS[0]][s] - by[LAWS[1]][s] for s in both])
    ranks = median_ci_ranks(len(d))
    out |= {"ndoab_lift_median_rmse_m": float(np.median([by[LAWS[0]][s] for s in both])),
            "bs_lift_median_rmse_m": float(np.median([by[LAWS[1]][s] for s in both])),
            "diff_median_m": float(np.median(d)),
            "diff_ci_m": [float(d[ranks[0]]), float(d[ranks[1]])] if ranks else None,
            "ndo_better": int((d < 0).sum())}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--levels", type=int, nargs="+", default=[5])
    ap.add_argument("--headings", type=float, nargs="+", default=[90.0])
    ap.add_argument("--seeds", type=int, default=8, help="seeds 0..N-1 (default 8)")
    ap.add_argument("--duration", type=float, default=708.0, help="flight length s")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", type=Path, help="write every flight and cell here")
    a = ap.parse_args(argv)
    jobs = list(itertools.product(CONDITIONS, LAWS, a.levels, a.headings, range(a.seeds),
                                  [a.duration]))
    t0 = time.monotonic()
    flights: list[dict[str, Any]] = []
    with ProcessPoolExecutor(a.jobs) as pool:
        for i, f in enumerate(pool.map(one, jobs, chunksize=8), 1):
            flights.append(f)
            if i % 50 == 0 or i == len(jobs):
                print(f"\r{i}/{len(jobs)} flights, {time.monotonic() - t0:.0f} s",
                      end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    cells = []
    print("| level | heading | disturbance | pairs | ndoab-lift median RMSE m | bs-lift median "
          "RMSE m | paired difference, median m | 95 % CI | NDO better in |")
    print("|---|---|---|---|---|---|---|---|---|")
    for level, heading, cond in itertools.product(a.levels, a.headings, CONDITIONS):
        fs = [f for f in flights if (f["level"], f["heading_deg"], f["condition"])
              == (level, heading, cond)]
        c = {"level": level, "heading_deg": heading, "condition": cond} | cell(fs)
        cells.append(c)
        if not c["pairs"]:
            print(f"| {level} | {heading:.0f} | {cond} | 0 | - | - | - | - | - |")
            continue
        ci = c["diff_ci_m"]
        ci_s = f"{ci[0]:+.3f} .. {ci[1]:+.3f}" if ci else "-"
        print(f"| {level} | {heading:.0f} | {cond} | {c['pairs']} | "
              f"{c['ndoab_lift_median_rmse_m']:.3f} | {c['bs_lift_median_rmse_m']:.3f} | "
              f"{c['diff_median_m']:+.3f} | {ci_s} | {c['ndo_better']}/{c['pairs']} |")
    if a.json:
        a.json.write_text(json.dumps({"args": {k: v for k, v in vars(a).items() if k != "json"},
                                      "wall_s": time.monotonic() - t0, "cells": cells,
                                      "flights": flights}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
