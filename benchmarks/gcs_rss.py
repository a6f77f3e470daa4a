"""Resident memory of gcs sim and its two children over a flight (issue 12 item 13, issue 24
item 6).

    .venv/bin/python benchmarks/gcs_rss.py [--duration 1200] [--rerun file|none]
        [--warm-up 300] [--env NAME=VALUE ...] [--json FILE]

Samples every 0.5 s the RSS (and its anonymous part) of the gcs process, the sitl-plant and
the autopilot, and the simulated time flown (the plant's truth record size). For each process:
the RSS once warmed up (the median over the tenth of the flight from ``--warm-up``, default
from a tenth of the flight on) and at the end of the flight (the median over its last tenth),
the growth between the two (MB and %) and the largest sample, the growth per simulated hour
fitted over the second half of the flight (a leak grows linearly; a warm-up does not), the
curve at each tenth of the flight and every sample. For gcs also its peak RSS over
the whole run, the summary included: the kernel's high-water mark of gcs alone (``VmHWM``,
sampled up to its last 0.5 s) and ``ru_maxrss`` from ``wait4`` (gcs or one of its children,
whichever peaked higher); and the .rrd's size.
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
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sitl_plant.process import TRUTH_COLUMNS  # noqa: E402

CHILDREN = {"sitl_plant": "sitl-plant", "autopilot": "autopilot"}
"""The ``python -m MODULE`` of each child, and its name in the report."""


def _rss_mb(pid: int) -> tuple[float, float] | None:
    """(resident, of which anonymous) MB of process ``pid`` (``/proc/PID/smaps_rollup``)."""
    try:
        kb = {f[0]: int(f[1]) for f in (line.split() for line in
              Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines()[1:]) if len(f) >= 2}
        return kb["Rss:"] / 1024, kb["Anonymous:"] / 1024
    except (OSError, KeyError, ValueError):
        return None


def _hwm_mb(pid: int) -> float | None:
    """The peak RSS so far of process ``pid`` (MB; ``VmHWM`` in ``/proc/PID/status``)."""
    try:
        line = next(ln for ln in Path(f"/proc/{pid}/status").read_text().splitlines()
                    if ln.startswith("VmHWM:"))
        return int(line.split()[1]) / 1024
    except (OSError, StopIteration, ValueError):
        return None


def _children(pid: int) -> dict[str, int]:
    """{report name: pid} of gcs's children found so far (by their ``-m MODULE``)."""
    found = {}
    try:
        kids = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        return found
    for kid in kids:
        try:
            argv = Path(f"/proc/{kid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        for module, name in CHILDREN.items():
            if module.encode() in argv:
                found[name] = int(kid)
    return found


def _slope_mb_per_h(t: np.ndarray, y: np.ndarray) -> float:
    return float(np.polyfit(t, y, 1)[0] * 3600) if len(t) > 2 else 0.0


def _median_in(t: np.ndarray, r: np.ndarray, lo: float, hi: float) -> float:
    """The median RSS of the samples with lo <= t < hi (the nearest sample if none)."""
    sel = (t >= lo) & (t < hi)
    return float(np.median(r[sel])) if sel.any() else float(r[min(int(np.searchsorted(t, lo)),
                                                                   len(r) - 1)])


def _report(samples: list[tuple[float, float, float]], t_end: float,
            warm_up_s: float | None) -> dict[str, Any]:
    """One process's numbers from its (sim s, RSS MB, anonymous MB) samples in flight.

    Warmed up: the median of the samples in the tenth of the flight that starts at
    ``warm_up_s`` (default a tenth of the flight); the end: the median of the samples in the
    flight's last tenth (before its last 0.5 s, which may hold the end of the flight). Growth
    is between the two: medians, as a process's RSS wobbles by a few MB around its level
    (buffers allocated and freed per flush); the largest sample is reported too."""
    a = np.array(samples)
    t, r, anon = a[:, 0], a[:, 1], a[:, 2]
    flying = t < t_end  # not the end (the flight is over: summary, files closed)
    if flying.sum() > 2:
        t, r, anon = t[flying], r[flying], anon[flying]
    half = t >= t[-1] / 2
    tenth = t_end / 10
    warm_at = tenth if warm_up_s is None else min(warm_up_s, t_end - 2 * tenth)
    warm = _median_in(t, r, warm_at, warm_at + tenth)
    end = _median_in(t, r, t_end - tenth, t_end)
    marks = [int(np.searchsorted(t, f * t[-1])) for f in np.linspace(0.1, 1.0, 10)]
    curve = [[round(float(t[min(i, len(t) - 1)]), 1), round(float(r[min(i, len(t) - 1)]), 1)]
             for i in marks]
    return {"warm_from_sim_s": round(float(warm_at), 1), "rss_mb_warm": round(warm, 1),
            "rss_mb_end_of_flight": round(end, 1),
            "growth_mb": round(end - warm, 1), "growth_pct": round(100 * (end - warm) / warm, 2),
            "rss_mb_max_in_flight": round(float(r.max()), 1),
            "growth_max_pct": round(100 * (float(r.max()) - warm) / warm, 2),
            "growth_mb_per_sim_hour_second_half": round(_slope_mb_per_h(t[half], r[half]), 2),
            "anon_growth_mb_per_sim_hour_second_half":
                round(_slope_mb_per_h(t[half], anon[half]), 2),
            "rss_curve_sim_s_mb": curve,
            "samples_sim_s_mb": [[round(float(x), 1), round(float(y), 1)]
                                 for x, y in zip(t, r, strict=True)]}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=1200.0)
    p.add_argument("--rerun", default="file")
    p.add_argument("--warm-up", type=float, default=None, metavar="S",
                   help="simulated seconds after which a process counts as warmed up "
                        "(default: a tenth of the flight)")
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
        samples: dict[str, list[tuple[float, float, float]]] = {
            "gcs": [], **{n: [] for n in CHILDREN.values()}}
        kids: dict[str, int] = {}
        status = rusage = None
        hwm = 0.0
        while status is None:
            if len(kids) < len(CHILDREN):
                kids |= _children(proc.pid)
            truth = out / "plant_truth.f64"
            sim_s = truth.stat().st_size / row / 100.0 if truth.exists() else 0.0
            for name, pid in {"gcs": proc.pid, **kids}.items():
                rss = _rss_mb(pid)
                if rss is not None and sim_s > 0:
                    samples[name].append((sim_s, *rss))
            hwm = max(hwm, _hwm_mb(proc.pid) or 0.0)
            pid, status, rusage = os.wait4(proc.pid, os.WNOHANG)
            if pid == 0:
                status = None
                time.sleep(0.5)
        proc.returncode = os.waitstatus_to_exitcode(status)
        rrd = out / "flight.rrd"
        rrd_mb = rrd.stat().st_size / 1e6 if rrd.exists() else 0.0
        t_end = (out / "plant_truth.f64").stat().st_size / row / 100.0
    assert rusage is not None
    res: dict[str, Any] = {
        "duration_s": args.duration, "rerun": args.rerun, "env": extra,
        "samples": len(samples["gcs"]), "wall_s": round(time.monotonic() - t_wall0, 1),
        "exit_code": proc.returncode, "rrd_mb": round(rrd_mb, 1),
        # ru_maxrss of a waited child: the largest of it and its waited-for children (kB)
        "gcs_peak_rss_mb_wait4": round(rusage.ru_maxrss / 1024, 1),
        "gcs_peak_rss_mb_vmhwm": round(hwm, 1),  # gcs alone, up to the last sample
        "gcs_rss_mb_end": round(samples["gcs"][-1][1], 1)}
    for name, s in samples.items():
        if s:
            res[name] = _report(s, t_end, args.warm_up)
    print(json.dumps(res))
    if args.json:
        args.json.write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
