"""Tune a law's gains for the honest plant (issue 22 item 1): scipy.optimize's differential
evolution (or Nelder-Mead) in log-gain space, a factor of 8 either side of the defaults, on
tuning seeds disjoint from the study's.

    .venv/bin/python scripts/tune_honest.py --law ndoab-lift \
        [--gains LIFT_K1 LIFT_K3 ATT_A2 ATT_A4 ATT_FILT_W HGT_FOLLOW_K] [--evals 120] \
        [--jobs 2] \
        [--json docs/results/tuning/ndoab-lift.json]

The cost of a gain vector is the mean over the tuning flights (the realistic preset with
everything on: level 5 at headings 180 / 135 / 90 / 45 / 0, level 6 at 180 / 90 / 0, level 7
at 135 / 90 / 0 (180 has no headway), seeds 1000 and 1001, 300 s each: the descent and 180 s
of hold) of

- rmse_m / level_flight_rmse_m for a completed flight (below 1: better than flying level);
- 10 + 10 x (the fraction of the flight not flown) for an impact, a stall or a divergence;
- plus 0.5 x the fraction of time the elevator command sits at its limit.

The K best gain sets of the search (``--validate K``, 5) are flown again on validation seeds
2000-2005 over the same cells, beside the law's honest set as it is (``current`` in the JSON:
the values ``gcs_tools.flight.honest_gains`` gives the tuned parameters), and the best there
is the one chosen (``chosen``; the current set on a tie): a search's set replaces the current
one only if it is better on seeds neither was chosen on. ``--validate-only`` does this for a
search already in ``--json``.

The study's seeds are 0-31 (docs/honest-seas.md): the tuning seeds start at 1000. The start
is the law's current defaults; every evaluation, the best gains and the cost of the defaults
go into the JSON (the tuning run, repeatable: the flights are seeded and Nelder-Mead is
deterministic).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import differential_evolution, minimize

from autopilot.params import BY_NAME
from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly
from gcs_tools.flight.honest_gains import HONEST_GAINS

CELLS: tuple[tuple[int, float], ...] = (
    (5, 180.0), (5, 135.0), (5, 90.0), (5, 45.0), (5, 0.0), (6, 180.0), (6, 90.0), (6, 0.0),
    (7, 135.0), (7, 90.0), (7, 0.0))
TUNING_SEEDS = (1000, 1001)
VALIDATION_SEEDS = (2000, 2001, 2002, 2003, 2004, 2005)
"""The top candidates of a search are flown again on these (neither the study's nor the
tuning's) and the best of them on these is chosen: with 2 seeds a cell, one lucky escape from
a gust that stalls most flights can make a gain set look best (``--validate``)."""
DURATION_S = 300.0
SPAN = 8.0
DEFAULT_GAINS = ("LIFT_K1", "LIFT_K3", "ATT_A2", "ATT_A4", "ATT_FILT_W", "HGT_FOLLOW_K")


def flight_cost(law: str, gains: dict[str, float], level: int, heading_deg: float,
                seed: int) -> dict[str, Any]:
    """One tuning flight and its cost (see module doc)."""
    spec = FlightSpec(controller=law, preset="realistic", sea_level=level, encounter="head",
                      seed=seed, honest=(("heading_deg", heading_deg),),
                      scenario=PaperScenario(duration_s=DURATION_S),
                      params=tuple(gains.items()))
    r = fly(spec)
    m = r.metrics()
    sat = float(np.mean(np.abs(r.series["elevator_cmd_rad"])
                        >= math.radians(BY_NAME["ELEV_MAX"].default) - 1e-9))
    flown = float(r.series["t_s"][-1]) / DURATION_S
    if m["outcome"] == "completed" and math.isfinite(m["level_flight_rmse_m"]):
        cost = m["rmse_m"] / m["level_flight_rmse_m"]
    else:
        cost = 10.0 + 10.0 * (1.0 - flown)
    return {"level": level, "heading_deg": heading_deg, "seed": seed,
            "outcome": str(m["outcome"]), "rmse_m": m["rmse_m"],
            "level_flight_rmse_m": m["level_flight_rmse_m"], "elevator_at_limit": sat,
            "cost": cost + 0.5 * sat}


def _one(args: tuple[str, dict[str, float], int, float, int]) -> dict[str, Any]:
    return flight_cost(*args)


def fly_set(pool: Executor, law: str, gains: dict[str, float], seeds: tuple[int, ...]
            ) -> list[dict[str, Any]]:
    """The gain set's flights over :data:`CELLS` at ``seeds`` (:func:`flight_cost`)."""
    return list(pool.map(_one, [(law, gains, lvl, mu, s) for lvl, mu in CELLS for s in seeds]))


def incumbent(law: str, gains: list[str], jobs: int) -> dict[str, Any]:
    """The values the law flies now on the honest plant (``HONEST_GAINS``, else the
    parameters' defaults) and their cost on the tuning flights: the set a search must beat."""
    current = HONEST_GAINS.get(law, {})
    values = {g: current.get(g, BY_NAME[g].default) for g in gains}
    with ProcessPoolExecutor(jobs) as pool:
        flights = fly_set(pool, law, values, TUNING_SEEDS)
    return {"gains": values, "cost": float(np.mean([f["cost"] for f in flights])),
            "incumbent": True}


def validate(law: str, history: list[dict[str, Any]], top: int, jobs: int,
             current: dict[str, Any]) -> list[dict[str, Any]]:
    """The ``current`` set (:func:`incumbent`) and the ``top`` distinct gain sets of
    ``history`` by tuning cost, each flown on :data:`VALIDATION_SEEDS` over :data:`CELLS`:
    [{gains, cost, validation_cost, ...}], the best validation cost first (the current set
    stays chosen unless a search's set beats it there)."""
    seen: set[tuple[float, ...]] = set()
    cands = [current]
    for h in sorted(history, key=lambda h: h["cost"]):
        key = tuple(round(v, 12) for v in h["gains"].values())
        if key not in seen:
            seen.add(key)
            cands.append(h)
        if len(cands) == top + 1:
            break
    out = []
    with ProcessPoolExecutor(jobs) as pool:
        for h in cands:
            flights = fly_set(pool, law, h["gains"], VALIDATION_SEEDS)
            vc = float(np.mean([f["cost"] for f in flights]))
            done = sum(f["outcome"] == "completed" for f in flights)
            label = "current set" if h.get("incumbent") else "validation"
            print(f"{label}: cost {vc:.3f} ({done}/{len(flights)} completed; tuning cost "
                  f"{h['cost']:.3f}) " + " ".join(f"{g}={v:.4g}" for g, v in h["gains"].items()),
                  flush=True)
            out.append({"gains": h["gains"], "cost": h["cost"], "validation_cost": vc,
                        "validation_completed": done, "validation_flights": len(flights),
                        "incumbent": bool(h.get("incumbent"))})
    return sorted(out, key=lambda c: (c["validation_cost"], not c["incumbent"]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--law", default="ndoab-lift")
    ap.add_argument("--gains", nargs="+", default=list(DEFAULT_GAINS))
    ap.add_argument("--evals", type=int, default=120, help="cost evaluations (default 120)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--method", default="de", choices=("de", "nelder-mead"),
                    help="de: scipy's differential evolution over the parameters' ranges "
                         "(global: the cost has cliffs where flights stop being flyable); "
                         "nelder-mead: local, from the defaults (default: de)")
    ap.add_argument("--seed", type=int, default=0, help="differential evolution's seed")
    ap.add_argument("--validate", type=int, default=5, metavar="K",
                    help="fly the K best gain sets again on the validation seeds and choose "
                         "the best there (0: the search's best; default 5)")
    ap.add_argument("--validate-only", action="store_true",
                    help="only the validation, of the search already in --json")
    args = ap.parse_args()
    if args.validate_only:
        if args.json is None or not args.json.exists():
            sys.exit("tune_honest: --validate-only needs the --json of a search")
        done = json.loads(args.json.read_text())
        gains = list(done["history"][0]["gains"])
        done["current"] = incumbent(done["law"], gains, args.jobs)
        done["validation"] = validate(done["law"], done["history"], max(1, args.validate),
                                      args.jobs, done["current"])
        done["chosen"] = done["validation"][0]
        args.json.write_text(json.dumps(done, indent=1, default=str))
        print("chosen: " + " ".join(f"{g}={v:.4g}" for g, v in done["chosen"]["gains"].items()))
        return
    for g in args.gains:
        if g not in BY_NAME:
            sys.exit(f"tune_honest: unknown parameter {g}")
    x0 = np.log([BY_NAME[g].default for g in args.gains])
    # the search range: a factor of SPAN either side of the default, within the parameter's
    lo = np.log([max(BY_NAME[g].min, BY_NAME[g].default / SPAN, 1e-3) for g in args.gains])
    hi = np.log([min(BY_NAME[g].max, BY_NAME[g].default * SPAN) for g in args.gains])
    history: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    pool = ProcessPoolExecutor(args.jobs)

    def cost(x: np.ndarray) -> float:
        xc = np.clip(x, lo, hi)
        gains = {g: float(np.exp(v)) for g, v in zip(args.gains, xc, strict=True)}
        flights = fly_set(pool, args.law, gains, TUNING_SEEDS)
        c = float(np.mean([f["cost"] for f in flights])) + float(np.sum((x - xc) ** 2))
        history.append({"gains": gains, "cost": c, "flights": flights})
        best = min(h["cost"] for h in history)
        print(f"[{len(history):3d}/{args.evals}] {time.perf_counter() - t0:6.0f} s  cost "
              f"{c:7.3f} (best {best:.3f})  "
              + " ".join(f"{g}={v:.3g}" for g, v in gains.items()), flush=True)
        return c

    try:
        if args.method == "de":
            popsize = 5
            # init="sobol" rounds the population up to a power of two (scipy's doc): the
            # budget's generations are counted on that population
            population = 2 ** math.ceil(math.log2(popsize * len(x0)))
            gens = max(1, args.evals // population - 1)
            res = differential_evolution(cost, list(zip(lo, hi, strict=True)), x0=x0,
                                         popsize=popsize, maxiter=gens, polish=False,
                                         seed=args.seed, tol=1e-3, init="sobol")
        else:
            simplex = np.vstack([x0] + [x0 + np.log(2.0) * np.eye(len(x0))[i]
                                        * (-1.0 if i % 2 else 1.0) for i in range(len(x0))])
            res = minimize(cost, x0, method="Nelder-Mead",
                           options={"maxfev": args.evals, "xatol": 0.02, "fatol": 0.005,
                                    "initial_simplex": simplex})
    finally:
        pool.shutdown()
    best = min(history, key=lambda h: h["cost"])
    out = {"law": args.law, "cells": CELLS, "seeds": TUNING_SEEDS, "duration_s": DURATION_S,
           "defaults": history[0], "best": best, "evaluations": len(history),
           "wall_s": time.perf_counter() - t0, "message": str(res.message),
           "history": [{"gains": h["gains"], "cost": h["cost"]} for h in history]}
    print(f"defaults cost {history[0]['cost']:.3f}; best {best['cost']:.3f}: "
          + " ".join(f"{g}={v:.4g}" for g, v in best["gains"].items()))
    for f in best["flights"]:
        print(f"  L{f['level']} mu={f['heading_deg']:5.0f} s{f['seed']} {f['outcome']:9s} "
              f"rmse {f['rmse_m']:.3f} m, level flight {f['level_flight_rmse_m']:.3f} m, "
              f"elevator at its limit {100 * f['elevator_at_limit']:.0f} %")
    if args.validate > 0:
        out["current"] = incumbent(args.law, args.gains, args.jobs)
        out["validation"] = validate(args.law, history, args.validate, args.jobs,
                                     out["current"])
        out["chosen"] = out["validation"][0]
        print("chosen: " + " ".join(f"{g}={v:.4g}" for g, v in out["chosen"]["gains"].items()))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1, default=str))


if __name__ == "__main__":
    main()
