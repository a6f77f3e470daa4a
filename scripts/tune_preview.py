"""Tune ``ndoab-preview``'s gains for the honest plant (issue 23 item 4), as
scripts/tune_honest.py tuned the other laws: scipy's differential evolution in log-gain
space (a factor of ``--span`` either side of the start), on tuning seeds disjoint from the
study's (0-7).

    .venv/bin/python scripts/tune_preview.py [--evals 60] [--jobs 2] [--json OUT]
        [--cells 5:180 5:0] [--start ROUND.json] [--more]

Cost of a gain vector: the mean over the tuning flights (realistic preset, everything on,
``--preview``, by default level 5 at headings 180 and 0 (``--cells``), seeds 1000 and 1001,
240 s) of rmse_m /
level_flight_rmse_m for a completed flight, 10 + 10 x the unflown fraction otherwise, plus
0.5 x the fraction of time the elevator command sits at its limit.
"""

from __future__ import annotations

import argparse
import json
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import differential_evolution

from autopilot.params import BY_NAME
from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly
from sitl_plant.preview import PreviewParams

CELLS = ((5, 180.0), (5, 0.0))
SEEDS = (1000, 1001)
DURATION_S = 240.0
START = {"LIFT_K1": 0.2705, "LIFT_K3": 2.743, "ATT_A2": 4.163, "ATT_A4": 11.44,
         "ATT_FILT_W": 5.102, "PV_WC": 2.5, "LIFT_L0": 20.0}
"""The first round's start: ndoab-lift's honest gains (its LIFT_L0 default) and PV_WC 2.5."""
EXTRA = {"PV_LEAD": 0.05, "PV_INV": 0.9}
"""Tuned too with ``--more`` (the third round): the feed-forward's lead and inversion."""


def flight_cost(gains: dict[str, float], level: int, heading_deg: float, seed: int) -> float:
    spec = FlightSpec(controller="ndoab-preview", preset="realistic", sea_level=level,
                      encounter="head" if heading_deg > 90.0 else "following", seed=seed,
                      honest=(("heading_deg", heading_deg),), preview=PreviewParams(),
                      scenario=PaperScenario(duration_s=DURATION_S),
                      params=tuple(gains.items()))
    r = fly(spec)
    m = r.metrics()
    sat = float(np.mean(np.abs(r.series["elevator_cmd_rad"])
                        >= math.radians(BY_NAME["ELEV_MAX"].default) - 1e-9))
    if m["outcome"] != "completed":
        return 10.0 + 10.0 * (1.0 - float(r.series["t_s"][-1]) / DURATION_S) + 0.5 * sat
    return float(m["rmse_m"] / m["level_flight_rmse_m"]) + 0.5 * sat


def _one(a: tuple[dict[str, float], int, float, int]) -> float:
    return flight_cost(*a)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--evals", type=int, default=60)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--span", type=float, default=4.0)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--more", action="store_true", help="also tune PV_LEAD and PV_INV")
    ap.add_argument("--cells", nargs="+", default=[f"{lv}:{hd:g}" for lv, hd in CELLS],
                    metavar="LEVEL:HEADING",
                    help="the tuning cells (default: 5:180 5:0)")
    ap.add_argument("--start", type=Path, default=None,
                    help="a JSON of an earlier round: start from its best")
    args = ap.parse_args()
    cells = [(int(c.split(":")[0]), float(c.split(":")[1])) for c in args.cells]
    start = dict(START) | (EXTRA if args.more else {})
    if args.start is not None:
        start |= json.loads(args.start.read_text())["best"]["gains"]
    names = list(start)
    x0 = np.log([start[n] for n in names])
    bounds = [(v - math.log(args.span), v + math.log(args.span)) for v in x0]
    log: list[dict[str, Any]] = []
    with ProcessPoolExecutor(args.jobs) as pool:
        def cost(x: np.ndarray) -> float:
            gains = {n: float(min(max(math.exp(v), BY_NAME[n].min), BY_NAME[n].max))
                     for n, v in zip(names, x, strict=True)}
            jobs = [(gains, lv, hd, sd) for lv, hd in cells for sd in SEEDS]
            c = float(np.mean(list(pool.map(_one, jobs))))
            log.append({"gains": gains, "cost": c})
            print(f"{len(log):3d} cost {c:.3f} " + " ".join(f"{n}={v:.4g}"
                                                          for n, v in gains.items()),
                  flush=True)
            return c
        c0 = cost(x0)
        popsize = max(1, args.evals // (len(names) * 2))
        res = differential_evolution(cost, bounds, popsize=popsize, maxiter=1, seed=0,
                                     init="sobol", polish=False, x0=x0)
    best = min(log, key=lambda e: e["cost"])
    print("start", c0, "best", best)
    if args.json:
        args.json.write_text(json.dumps({"cells": cells, "start_cost": c0, "best": best,
                                         "evals": log,
                                         "result": float(res.fun)}, indent=1))


if __name__ == "__main__":
    main()
