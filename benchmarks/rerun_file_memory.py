"""The recording path alone, in-process: RSS of FlightLogger -> rr.FileSink over simulated hours
(issue 12 item 13).

    .venv/bin/python benchmarks/rerun_file_memory.py [--hours 4] [--batch-s 1] [--no-footer]
        [--no-properties] [--no-3d] [--json FILE]

Logs synthetic frames (every plotted signal, the 3D pose, trail and the sea sheet of the default
flight's wave field; 100 Hz) in ``--batch-s`` simulated-second batches as ``gcs sim``'s rerun
thread does, flushing every 10 batches, and samples this process's RSS each simulated minute.
Reports the curve, the growth per simulated hour over the second half, the chunks sent
(``send_columns`` calls) and the growth per chunk. ``--no-footer`` writes the file without
rerun's footer (``FileSink(write_footer=False)``), whose manifest holds one row per chunk with
a column per component in memory until the file is closed.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("RERUN_ANALYTICS", "0")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import rerun as rr  # noqa: E402

from autopilot.reference import PaperScenario  # noqa: E402
from gcs_tools.flight import FlightSpec  # noqa: E402
from gcs_tools.review.logger import FlightLogger, new_recording, run_properties  # noqa: E402
from gcs_tools.review.plots import PLOTS, Series  # noqa: E402
from gcs_tools.review.scene import DEFAULT_VIEW, flight_waves  # noqa: E402

RATE_HZ = 100


def _rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def _series(t0_s: float, n: int) -> Series:
    t = t0_s + np.arange(n) / RATE_HZ
    keys = {k for p in PLOTS for k in p.needs} | {"x_m", "h_cal_m", "theta_rad"}
    s = {k: 0.1 * np.sin(0.3 * t + i) for i, k in enumerate(sorted(keys))}
    s["lyapunov"] = s.get("lyapunov", np.zeros(n)) ** 2
    s["envelope_mask"] = np.zeros(n)
    s["x_m"], s["h_cal_m"], s["t_s"] = 30.0 * t, 15.0 + s["h_cal_m"], t
    return s


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--hours", type=float, default=4.0)
    p.add_argument("--batch-s", type=float, default=1.0)
    p.add_argument("--no-footer", action="store_true")
    p.add_argument("--no-properties", action="store_true")
    p.add_argument("--no-3d", action="store_true")
    p.add_argument("--json", type=Path, default=None)
    a = p.parse_args()
    duration_s = a.hours * 3600.0
    spec = FlightSpec(scenario=PaperScenario(duration_s=duration_s))
    n = int(round(a.batch_s * RATE_HZ))
    with tempfile.TemporaryDirectory() as d:
        rec = new_recording("rerun-file-memory")
        rec.set_sinks(rr.FileSink(str(Path(d) / "m.rrd"), write_footer=not a.no_footer))
        chunks = 0
        send = rec.send_columns

        def counted(*args: Any, **kw: Any) -> Any:
            nonlocal chunks
            chunks += 1
            return send(*args, **kw)

        rec.send_columns = counted  # type: ignore[method-assign]
        view = None if a.no_3d else DEFAULT_VIEW
        log = FlightLogger(rec, waves=None if a.no_3d else flight_waves(spec), view=view)
        log.begin({} if a.no_properties else run_properties(spec, "benchmark", None))
        t0 = time.monotonic()
        curve: list[tuple[float, float]] = []
        chunks_at: list[int] = []
        k = 0
        next_mark = 0.0
        while k * a.batch_s < duration_s:
            log.log_series(_series(k * a.batch_s, n))
            k += 1
            if k % 10 == 0:
                rec.flush(timeout_sec=60.0)
            if k * a.batch_s >= next_mark:
                curve.append((k * a.batch_s, _rss_mb()))
                chunks_at.append(chunks)
                next_mark += 60.0
        rec.flush(timeout_sec=60.0)
        rss_closing = _rss_mb()
        rec.disconnect()
        rrd_mb = (Path(d) / "m.rrd").stat().st_size / 1e6
    t = np.array([c[0] for c in curve])
    r = np.array([c[1] for c in curve])
    half = t >= t[-1] / 2
    slope = float(np.polyfit(t[half], r[half], 1)[0] * 3600)
    i_half = int(np.argmax(half))
    per_chunk = (r[-1] - r[i_half]) * 1024 * 1024 / max(chunks_at[-1] - chunks_at[i_half], 1)
    hourly = [round(float(r[min(int(np.searchsorted(t, h * 3600.0)), len(r) - 1)]), 1)
              for h in range(int(a.hours) + 1)]
    res = {"hours": a.hours, "batch_s": a.batch_s, "footer": not a.no_footer,
           "properties": not a.no_properties, "view_3d": not a.no_3d, "batches": k,
           "chunks": chunks, "rss_mb_each_sim_hour": hourly,
           "growth_mb_per_sim_hour_second_half": round(slope, 2),
           "growth_bytes_per_chunk_second_half": round(float(per_chunk)),
           "rss_mb_before_close": round(rss_closing, 1), "rrd_mb": round(rrd_mb, 1),
           "wall_s": round(time.monotonic() - t0, 1)}
    print(json.dumps(res))
    if a.json:
        a.json.write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
