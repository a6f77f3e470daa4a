"""The lowest-safe-height table of docs/honest-seas.md (issue 22 item 3): ``gcs safe-height``'s
search (gcs_tools.experiments.safe_height) for every law, sea level, heading and mode asked
for, on the realistic preset with everything on; 59 flights a height (seeds 0-58), a 1 m
margin, a 0.5 m grid from 1 to 20 m, 300 s flights (180 s of hold).

    .venv/bin/python scripts/safe_height_table.py [--laws ndoab-lift] [--levels 4 5 6 7]
        [--headings 180 135 90 45 0] [--modes mean clearance] [--jobs 2]
        [--out docs/honest-seas/safe]

Each entry is written to OUT/LAW-LLEVEL-hHEADING-MODE.json as soon as it is found, then the
table is printed. An entry already there is read, not flown again (a rerun continues), if it
was found for the configuration flown now (its ``config``: the campaign's flight key, which
covers the law's parameters as resolved). One found before a change of the law is searched
again, its old answer first (``lowest_safe_height``'s hint: two trials when the change left
it as it was). Headings where the airframe cannot make headway are listed as refused.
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

from autopilot.params import HEIGHT_MODES
from autopilot.reference import PaperScenario
from gcs_tools.experiments.campaign_spec import flight_key
from gcs_tools.experiments.safe_height import HeightTrial, lowest_safe_height
from gcs_tools.flight import FlightSpec

FLIGHTS = 59
MARGIN_M = 1.0
DURATION_S = 300.0
TOP_M = 20.0


def cell_spec(law: str, level: int, heading: float, mode: str) -> FlightSpec:
    """The flight a cell's search starts from (seed and height set per trial)."""
    return FlightSpec(controller=law, preset="realistic", sea_level=level, encounter="head",
                      honest=(("heading_deg", heading),),
                      params=(("HGT_MODE", float(HEIGHT_MODES.index(mode))),),
                      scenario=PaperScenario(duration_s=DURATION_S))


def config(spec: FlightSpec) -> str:
    """What an entry was found for: the campaign's key of the cell's flight (a digest of the
    spec and of the law's parameters as resolved)."""
    return flight_key(spec, "safe-height")


def entry(spec: FlightSpec, law: str, level: int, heading: float, mode: str,
          pool: ProcessPoolExecutor, jobs: int, hint_m: float | None = None) -> dict[str, Any]:
    """One search from the cell's flight ``spec``, as the JSON ``gcs safe-height --json``
    writes (plus the cell's keys); ``hint_m`` an old answer to try first."""
    cell = {"law": law, "level": level, "heading_deg": heading, "height_mode": mode,
            "flights": FLIGHTS, "margin_m": MARGIN_M, "duration_s": DURATION_S}
    try:
        spec.plant_config()
    except ValueError as exc:
        return cell | {"refused": str(exc), "lowest_m": None, "trials": []}
    t0 = time.monotonic()
    result = lowest_safe_height(spec, list(range(FLIGHTS)), 1.0, TOP_M, 0.5, MARGIN_M, pool,
                                jobs, hint_m=hint_m)
    return cell | {"key": spec.key(), "config": config(spec), "lowest_m": result.lowest_m,
                   "wall_s": time.monotonic() - t0,
                   "trials": [t.__dict__ for t in result.trials]}


def setter(e: dict[str, Any]) -> str:
    """The trial one grid step below the lowest safe height (the flight that sets it)."""
    if e.get("refused"):
        return "refused: no headway"
    lowest = e["lowest_m"]
    if lowest is None:
        return f"none up to {TOP_M:g} m"
    below = [HeightTrial(**t) for t in e["trials"] if not t["passed"]
             and t["height_m"] < lowest]
    if not below:
        return "the grid's lowest height"
    t = max(below, key=lambda t: t.height_m)
    what = (f"came to {t.worst_clearance_m:.2f} m" if t.worst_outcome == "completed"
            else t.worst_outcome)
    return f"{t.height_m:g} m: seed {t.worst_seed} {what}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--laws", nargs="+", default=["ndoab-lift"])
    ap.add_argument("--levels", type=int, nargs="+", default=[4, 5, 6, 7])
    ap.add_argument("--headings", type=float, nargs="+", default=[180.0, 135.0, 90.0, 45.0,
                                                                   0.0])
    ap.add_argument("--modes", nargs="+", default=["mean", "clearance"],
                    choices=HEIGHT_MODES)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("docs/honest-seas/safe"))
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    rows = []
    cells = list(itertools.product(a.laws, a.levels, a.headings, a.modes))
    with ProcessPoolExecutor(a.jobs) as pool:
        for i, (law, level, heading, mode) in enumerate(cells, 1):
            path = a.out / f"{law}-L{level}-h{heading:.0f}-{mode}.json"
            spec = cell_spec(law, level, heading, mode)
            old = json.loads(path.read_text()) if path.exists() else None
            # a stored entry holds if found for this configuration; a refusal always does
            # (no headway does not depend on the law)
            if old is not None and (old.get("refused") or old.get("config") == config(spec)):
                e = old
            elif old is None:
                e = entry(spec, law, level, heading, mode, pool, a.jobs)
                path.write_text(json.dumps(e, indent=1, default=str))
            else:
                print(f"[{i}/{len(cells)}] {law} L{level} heading {heading:.0f} {mode}: "
                      f"found for another configuration ({old['lowest_m']} m); searching "
                      "again from it", file=sys.stderr, flush=True)
                e = entry(spec, law, level, heading, mode, pool, a.jobs, old["lowest_m"])
                e["before_m"] = old["lowest_m"]
                path.write_text(json.dumps(e, indent=1, default=str))
            rows.append(e)
            print(f"[{i}/{len(cells)}] {law} L{level} heading {heading:.0f} {mode}: "
                  f"{e['lowest_m']} m ({setter(e)})", file=sys.stderr, flush=True)
    print("| law | mode | level | heading | lowest safe hold height m | one step lower |")
    print("|---|---|---|---|---|---|")
    for e in rows:
        low = "-" if e["lowest_m"] is None else f"{e['lowest_m']:g}"
        print(f"| {e['law']} | {e['height_mode']} | {e['level']} | {e['heading_deg']:.0f} | "
              f"{low} | {setter(e)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
