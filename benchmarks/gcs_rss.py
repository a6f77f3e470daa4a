"""gcs sim's resident memory over a flight, with rerun on or off (issue 12 item 13).

    .venv/bin/python benchmarks/gcs_rss.py [--duration 1200] [--rerun file|none]
        [--env NAME=VALUE ...] [--json FILE]

Samples the RSS (and its anonymous part) of the gcs process every 0.5 s and the simulated time
flown (the plant's truth record size); reports the RSS once the flight is under way (after
rerun's start-up), at the last sample in flight and at the end (the summary reads the whole
records), the growth per simulated hour fitted over the second half of the flight (a leak grows
linearly; a warm-up does not), the curve at each tenth of the flight and the .rrd's size.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sitl_plant.process import TRUTH_COLUMNS  # noqa: E402


def _rss_mb(pid: int) -> tuple[float, float] | None:
    """(resident, of which anonymous) MB of process ``pid`` (``/proc/PID/smaps_rollup``)."""
    try:
        kb = {f[0]: int(f[1]) for f in (line.split() for line in
              Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines()[1:]) if len(f) >= 2}
        return kb["Rss:"] / 1024, kb["Anonymous:"] / 1024
    except (OSError, KeyError, ValueError):
        return None


def _slope_mb_per_h(t: np.ndarray, y: np.ndarray) -> float:
    return float(np.polyfit(t, y, 1)[0] * 3600) if len(t) > 2 else 0.0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=1200.0)
    p.add_argument("--rerun", default="file")
    p.add_argument("--env", action="append", default=[], metavar="NAME=VALUE",
                   help="extra environment for gcs sim (repeatable), e.g. MALLOC_ARENA_MAX=2")
    p.add_argument("--json", type=Path, default=None)
    args = p.parse_args()
    extra = dict(e.split("=", 1) for e in args.env)
    t_wall0 = time.monotonic()
    with tempfile.TemporaryDirectory() as d:
        out = Path(d)
        env = {**os.environ, "RERUN_ANALYTICS": "0", **extra}
        proc = subprocess.Popen(
            [sys.executable, "-m", "gcs_tools", "sim", "--quiet", "--out", str(out),
             "--duration", str(args.duration), "--rerun", args.rerun, "--gcs-port", "0"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        row = 8 * len(TRUTH_COLUMNS)
        samples: list[tuple[float, float, float]] = []  # (sim s, RSS MB, anonymous MB)
        while proc.poll() is None:
            rss = _rss_mb(proc.pid)
            truth = out / "plant_truth.f64"
            sim_s = truth.stat().st_size / row / 100.0 if truth.exists() else 0.0
            if rss is not None and sim_s > 0:
                samples.append((sim_s, *rss))
            time.sleep(0.5)
        rrd = out / "flight.rrd"
        rrd_mb = rrd.stat().st_size / 1e6 if rrd.exists() else 0.0
    wall_s = time.monotonic() - t_wall0
    a = np.array(samples)
    t, r, anon = a[:, 0], a[:, 1], a[:, 2]
    end_mb = float(r[-1])
    flying = t < t[-1]  # not the end (summary: the whole records read at once)
    t, r, anon = t[flying], r[flying], anon[flying]
    half = t >= t[-1] / 2
    early = r[t >= min(60.0, t[-1] / 4)][0]
    # the curve, one point per simulated tenth of the flight (levels off or not)
    marks = [int(np.searchsorted(t, f * t[-1])) for f in np.linspace(0.1, 1.0, 10)]
    curve = [[round(float(t[min(i, len(t) - 1)]), 1), round(float(r[min(i, len(t) - 1)]), 1)]
             for i in marks]
    res = {"duration_s": args.duration, "rerun": args.rerun, "env": extra,
           "samples": len(samples), "wall_s": round(wall_s, 1),
           "rss_mb_after_60s_sim": float(early), "rss_mb_last_in_flight": float(r[-1]),
           "rss_mb_end": end_mb, "rss_mb_max": float(r.max()),
           "growth_mb_per_sim_hour_second_half": _slope_mb_per_h(t[half], r[half]),
           "anon_growth_mb_per_sim_hour_second_half": _slope_mb_per_h(t[half], anon[half]),
           "rss_curve_sim_s_mb": curve, "rrd_mb": round(rrd_mb, 1),
           "exit_code": proc.returncode}
    print(json.dumps(res))
    if args.json:
        args.json.write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
