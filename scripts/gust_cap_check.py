"""The gust floor's cap per lift law (issue 22; docs/paper-notes.md 50): each SPD_GUST_VMAX
asked for, over the law's honest set, flown on the tuning flights (level 7, 708 s, headings
135 / 90 / 0, seeds 1000-1031) and through scripts/long_flight_check.py's 708 s test (seeds
2000-2007). Prints, a cap a line, the tuning flights lost and whether the test passes;
writes every flight to OUT (docs/results/tuning/gust-cap-50.json came from these flights).

    .venv/bin/python scripts/gust_cap_check.py --law ndoab-lift --caps 31 32 33 \
        --out caps.json

The rule of paper-notes 50: the fewest tuning flights lost among the caps that pass the test
(a law that passes at none: the fewest lost over both).
"""

from __future__ import annotations

import argparse
import itertools
import json
from concurrent.futures import ProcessPoolExecutor

from long_flight_check import CELLS, SEEDS, judge, one  # scripts/: the 708 s test

from gcs_tools.flight.honest_gains import HONEST_GAINS

TUNING_SEEDS = range(1000, 1032)
TUNING_HEADINGS = (135.0, 90.0, 0.0)
TUNING_LEVEL = 7


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--law", required=True, choices=["ndoab-lift", "bs-lift", "pid-lift",
                                                     "tecs"])
    ap.add_argument("--caps", nargs="+", type=float, default=[31.0, 32.0, 33.0],
                    help="SPD_GUST_VMAX values, m/s (default: %(default)s)")
    ap.add_argument("--out", required=True, help="every flight, as JSON")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    res = []
    with ProcessPoolExecutor(a.jobs) as pool:
        for cap in a.caps:
            gains = HONEST_GAINS[a.law] | {"SPD_GUST_VMAX": cap}
            tuning = list(pool.map(one, [(a.law, gains, TUNING_LEVEL, mu, s) for mu, s in
                                         itertools.product(TUNING_HEADINGS, TUNING_SEEDS)]))
            test = list(pool.map(one, [(a.law, gains, lv, mu, s) for (lv, mu), s in
                                       itertools.product(CELLS, SEEDS)]))
            cells = judge(test)
            lost = sum(f[3] != "completed" for f in tuning)
            test_lost = sum(f[3] != "completed" for f in test)
            passed = all(c["met"] for c in cells)
            res.append({"law": a.law, "cap_m_s": cap, "tuning_lost": lost,
                        "test_passed": passed, "test_lost": test_lost, "cells": cells,
                        "tuning": tuning, "test": test})
            print(f"{a.law} cap {cap:g} m/s: {lost} of {len(tuning)} tuning flights lost; "
                  f"708 s test {'PASS' if passed else 'fail'} ({test_lost} of {len(test)} "
                  "lost)", flush=True)
    with open(a.out, "w") as f:
        json.dump(res, f)


if __name__ == "__main__":
    main()
