"""HGT_CLR_K for the honest plant (issue 22; docs/paper-notes.md 35): clearance mode with
h_cmd = H_MIN (5 m) for k in 1.25 / 1.5 / 1.75 / 2, the lift laws, levels 4-6, headings
180 / 90 / 0, seeds 1000-1007 (not the study's), 300 s, everything on. Prints per law and k
the completed flights, the lowest min clearance and the flights below H_MIN at each level;
writes every flight to OUT.json (docs/results/hgt-clr-k/honest-plant.json).

    .venv/bin/python scripts/choose_hgt_clr_k_honest.py OUT.json [--laws LAW ...] [--ks K ...]
"""

from __future__ import annotations

import argparse
import itertools
import json
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly

KS = (1.25, 1.5, 1.75, 2.0)
LAWS = ("ndoab-lift", "bs-lift", "pid-lift")
LEVELS = (4, 5, 6)
HEADINGS = (180.0, 90.0, 0.0)
SEEDS = range(1000, 1008)
H_MIN_M = 5.0


def one(job: tuple[str, float, int, float, int]) -> tuple[Any, ...]:
    """(law, k, level, heading, seed, outcome, min clearance m) of one flight."""
    law, k, lv, hd, seed = job
    spec = FlightSpec(controller=law, preset="realistic", sea_level=lv, encounter="head",
                      seed=seed, honest=(("heading_deg", hd),),
                      params=(("HGT_MODE", 2.0), ("HGT_CLR_K", k)),
                      scenario=PaperScenario(duration_s=300.0, final_h_m=H_MIN_M))
    try:
        m = fly(spec).metrics()
    except ValueError:  # no headway
        return law, k, lv, hd, seed, "refused", None
    return law, k, lv, hd, seed, str(m["outcome"]), m["min_clearance_m"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out", nargs="?", default="clrk.json", help="every flight, as JSON")
    ap.add_argument("--laws", nargs="+", default=list(LAWS), help="default: %(default)s")
    ap.add_argument("--ks", nargs="+", type=float, default=list(KS),
                    help="HGT_CLR_K values (default: %(default)s)")
    a = ap.parse_args()
    jobs = list(itertools.product(a.laws, a.ks, LEVELS, HEADINGS, SEEDS))
    with ProcessPoolExecutor(2) as pool:
        res = list(pool.map(one, jobs, chunksize=4))
    with open(a.out, "w") as f:
        json.dump(res, f)
    for law, k in itertools.product(a.laws, a.ks):
        row = []
        for lv in LEVELS:
            flown = [x for x in res if x[0] == law and x[1] == k and x[2] == lv]
            clr = [x[6] for x in flown if x[5] == "completed"]
            row.append(f"L{lv} {len(clr)}/{len(flown)} min {min(clr):.2f} below "
                       f"{sum(c < H_MIN_M for c in clr)}" if clr else f"L{lv} 0/{len(flown)}")
        print(law, k, " | ".join(row), flush=True)


if __name__ == "__main__":
    main()
