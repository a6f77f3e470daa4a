"""ndoab-preview's robustness on many seeds (issue 23): its honest gains against a changed
pitch command filter, on the realistic preset with everything on and ``--preview``.

    .venv/bin/python scripts/preview_robustness.py FILT_WS H_M LEVEL HEADING_DEG N OUT.json

FILT_WS: comma-separated ATT_FILT_W values (rad/s), ``tuned`` for the honest gains' own;
each flies seeds 0..N-1 at hold height H_M (300 s flights). Prints per value the outcomes,
the median rmse_m and level_flight_rmse_m, the lowest clearance and the seeds that did not
complete; writes every flight (filt_w, seed, h, level, heading, outcome, rmse_m,
min_clearance_m, level_flight_rmse_m, sim_time_s) to OUT.json (docs/results/
preview-safe-height/screen-*.json).
"""

from __future__ import annotations

import collections
import json
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly
from sitl_plant.preview import PreviewParams

Job = tuple[float | None, int, float, int, float]


def one(job: Job) -> tuple[Any, ...]:
    """One flight's row (module doc)."""
    filt_w, seed, h_m, level, heading = job
    params = () if filt_w is None else (("ATT_FILT_W", filt_w),)
    spec = FlightSpec(controller="ndoab-preview", preset="realistic", sea_level=level,
                      encounter="head", seed=seed, honest=(("heading_deg", heading),),
                      preview=PreviewParams(), params=params,
                      scenario=PaperScenario(duration_s=300.0, final_h_m=h_m))
    m = fly(spec).metrics()
    return (filt_w, seed, h_m, level, heading, str(m["outcome"]), m["rmse_m"],
            m["min_clearance_m"], m["level_flight_rmse_m"], m["sim_time_s"])


def main() -> int:
    if len(sys.argv) != 7:
        print(__doc__, file=sys.stderr)
        return 2
    filt_ws = [None if x == "tuned" else float(x) for x in sys.argv[1].split(",")]
    h_m, level, heading, n = (float(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]),
                              int(sys.argv[5]))
    jobs = [(fw, s, h_m, level, heading) for fw in filt_ws for s in range(n)]
    with ProcessPoolExecutor(1) as ex:
        rows = list(ex.map(one, jobs))
    with open(sys.argv[6], "w") as f:
        json.dump(rows, f)
    for fw in filt_ws:
        rs = [r for r in rows if r[0] == fw]
        outcomes = collections.Counter(r[5] for r in rs)
        print(f"ATT_FILT_W {fw or 'tuned'}: {dict(outcomes)}, median rmse "
              f"{statistics.median(r[6] for r in rs):.3f} m against "
              f"{statistics.median(r[8] for r in rs):.3f} m, lowest clearance "
              f"{min(r[7] for r in rs):.2f} m, not completed: "
              f"{[r[1] for r in rs if r[5] != 'completed']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
