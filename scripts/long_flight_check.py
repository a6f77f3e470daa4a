"""The done-when's 708 s test on seeds no one tunes or studies (issue 22; docs/paper-notes.md
49): each candidate gain set of a law, flown over the paper scenario (708 s, the hold at
15 m) at levels 5 and 7, headings 180 / 135 / 90 / 0 (7 cells with headway), seeds
2000-2007. A set passes if every flight completes and every cell's median rmse_m is below
its median level_flight_rmse_m. Prints one line a set; writes every flight to OUT.

The candidates are the rows of a validation JSON (docs/results/tuning/
lift-laws-validation-49.json: each run's ``gains`` over its ``extra``) for the law whose
``extra`` holds every ``--with`` name; ``--before NAME=VALUE ...`` adds the set the law
flew before (its honest set with those values over it).

    .venv/bin/python scripts/long_flight_check.py --law ndoab-lift \
        --candidates docs/results/tuning/lift-laws-validation-49.json \
        --with ATT_PMAX FS_ENVL_ENABLE --out checks.json
"""

from __future__ import annotations

import argparse
import itertools
import json
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from gcs_tools.flight import FlightSpec, fly

SEEDS = range(2000, 2008)
CELLS = [(5, mu) for mu in (180.0, 135.0, 90.0, 0.0)] + [(7, mu) for mu in (135.0, 90.0, 0.0)]


def one(job: tuple[str, dict[str, float], int, float, int]) -> tuple[Any, ...]:
    """(level, heading, seed, outcome, rmse_m, level_flight_rmse_m) of one 708 s flight."""
    law, gains, level, heading_deg, seed = job
    spec = FlightSpec(controller=law, preset="realistic", sea_level=level, encounter="head",
                      seed=seed, honest=(("heading_deg", heading_deg),),
                      params=tuple(gains.items()))
    m = fly(spec).metrics()
    return (level, heading_deg, seed, str(m["outcome"]), float(m["rmse_m"]),
            float(m["level_flight_rmse_m"]))


def judge(flights: list[tuple[Any, ...]]) -> list[dict[str, Any]]:
    """Per cell: completed, flown, the medians and whether the cell meets the test."""
    out = []
    for level, mu in CELLS:
        cell = [f for f in flights if f[0] == level and f[1] == mu]
        ok = [f for f in cell if f[3] == "completed"]
        rmse = float(np.median([f[4] for f in ok])) if ok else float("nan")
        base = float(np.median([f[5] for f in ok])) if ok else float("nan")
        out.append({"level": level, "heading_deg": mu, "completed": len(ok),
                    "flown": len(cell), "rmse_m": rmse, "baseline_m": base,
                    "met": len(ok) == len(cell) and rmse < base})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--law", required=True)
    ap.add_argument("--candidates", required=True, help="a validation JSON (module doc)")
    ap.add_argument("--with", dest="with_", nargs="*", default=[],
                    help="only the runs whose extra holds these parameters")
    ap.add_argument("--before", nargs="*", default=None, metavar="NAME=VALUE",
                    help="also fly the law's run named 'current' with these values over it")
    ap.add_argument("--out", required=True)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    with open(a.candidates) as f:
        runs = [r for r in json.load(f)["runs"] if r["law"] == a.law]
    sets = [(r["name"], r["gains"] | r["extra"]) for r in runs
            if all(k in r["extra"] for k in a.with_)]
    if a.before is not None:
        cur = next(r["gains"] for r in runs if r["name"] == "current")
        over = {k: float(v) for k, v in (kv.split("=") for kv in a.before)}
        sets.insert(0, ("before", cur | over))
    res = []
    with ProcessPoolExecutor(a.jobs) as pool:
        for name, gains in sets:
            jobs = [(a.law, gains, lv, mu, s) for (lv, mu), s in itertools.product(CELLS, SEEDS)]
            flights = list(pool.map(one, jobs))
            cells = judge(flights)
            passed = all(c["met"] for c in cells)
            res.append({"name": name, "gains": gains, "passed": passed, "cells": cells,
                        "flights": flights})
            print(a.law, name, "PASS" if passed else "fail", " ".join(
                f"L{c['level']}/{c['heading_deg']:.0f}:{c['completed']}/{c['flown']},"
                f"{c['rmse_m'] / c['baseline_m']:.2f}" for c in cells), flush=True)
    with open(a.out, "w") as f:
        json.dump(res, f)


if __name__ == "__main__":
    main()
