"""How high a clearance-mode flight flies above the mean surface (issue 23 item 4): the
safe-height search (``gcs safe-height``) says at which H_MIN no flight of 59 comes within 1 m
of the sea; this says what that costs, the height flown above the mean surface.

    .venv/bin/python scripts/clearance_flown_height.py LAW H_MIN N [NAME=VALUE ...]

Flies seeds 0..N-1 of LAW in height mode clearance with h_cmd = H_MIN (the search's
``with_height``: the same flights), realistic preset, level 5, head seas (180 deg), 300 s,
``--preview`` for ``ndoab-preview``; NAME=VALUE are extra parameters. Prints per flight the
outcome, the mean true height above the mean surface (h + eta) from 100 s, the lowest
clearance and the rmse, then a summary line (docs/results/preview-safe-height/
clearance-flown-height-*.txt).
"""

from __future__ import annotations

import statistics
import sys

import numpy as np

from autopilot.reference import PaperScenario
from gcs_tools.experiments.safe_height import with_height
from gcs_tools.flight import FlightSpec, fly
from sitl_plant.preview import PreviewParams

HOLD_FROM_S = 100.0


def main() -> int:
    if len(sys.argv) < 4:
        print(__doc__, file=sys.stderr)
        return 2
    law, h_min, n = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
    extra = tuple((kv.split("=")[0], float(kv.split("=")[1])) for kv in sys.argv[4:])
    base = FlightSpec(controller=law, preset="realistic", sea_level=5, encounter="head",
                      honest=(("heading_deg", 180.0),),
                      preview=PreviewParams() if law == "ndoab-preview" else None,
                      params=(("HGT_MODE", 2.0), *extra),
                      scenario=PaperScenario(duration_s=300.0))
    rows = []
    for seed in range(n):
        r = fly(with_height(base, h_min, seed))
        m, s = r.metrics(), r.series
        hold = s["t_s"] > HOLD_FROM_S
        z = float(np.mean((s["h_m"] + s["eta_m"])[hold]))
        rows.append((seed, str(m["outcome"]), z, m["min_clearance_m"]))
        print(f"{seed} {m['outcome']} z_mean {z:.2f} minclr {m['min_clearance_m']:.2f} "
              f"rmse {m['rmse_m']:.3f}", flush=True)
    zs = [r[2] for r in rows]
    print(f"SUMMARY {law} H_MIN {h_min:g} {dict(extra)}: completed "
          f"{sum(r[1] == 'completed' for r in rows)} of {n}, lowest clearance "
          f"{min(r[3] for r in rows):.2f} m, height above the mean surface median "
          f"{statistics.median(zs):.2f} m (min {min(zs):.2f}, max {max(zs):.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
