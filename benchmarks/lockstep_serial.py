"""The lockstep's work per frame without sockets: both sides of `gcs sim`'s exchange in one
process, the datagrams handed over in memory, so that a busy machine (where the two-process
RTF measures the scheduler) still says what a frame costs.

    .venv/bin/python benchmarks/lockstep_serial.py [--duration 200] [--rounds 3] \
        [--json benchmarks/results/lockstep_serial.json]

Per frame, as the two processes do it: the plant's compiled frame (``sitl_plant._frame``:
the reply applied, the frame integrated, the next sensor datagram, signed) and, with
``--preview``'s sensor, its scan as a PREVIEW datagram (``sitl_plant.process._PreviewSender``;
handed over before the frame's sensors, which any revision's autopilot takes: in one process
the order changes nothing, in two it changes what overlaps); the autopilot's
``PlantLinkEndpoint.on_datagram`` on the sensors (decode, step, signed reply) and on the
scan (decode, into the predictor). Left out: the sockets, the spin, the records and the
tlog. Cases: the paper flight (ndoab, level 7), the realistic head-sea flight (level 5,
honest plant) with ndoab-lift, and issue 23's preview flight (ndoab-preview, the sensor's
defaults). The flights are interleaved, ``--rounds`` times; the
table gives the median CPU time a frame (``time.process_time``) and each side's share (wall
time of its calls), and an estimate of ``gcs sim``'s rtf_100hz on an idle machine: one frame's
work plus ``--hop-us`` (a round trip of two busy-waiting processes on loopback, the spin
floor: 7-11 us on this machine when idle, docs/benchmarks.md).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # as the gcs / sitl-plant entry points do

import argparse
import json
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

from autopilot.vehicle import PlantLinkEndpoint, Vehicle
from gcs_tools.commands import build_parser
from gcs_tools.commands.fly import spec_from_args
from gcs_tools.flight import FlightSpec
from seaskim._jit import fast_entry
from seaskim.wire import LinkSigning, frame_period_us
from sitl_plant import _frame
from sitl_plant.lockstep import PlantLockstep
from sitl_plant.plant import Plant
from sitl_plant.process import PLANT_COMPID, RunOptions, _PreviewSender

_NO_ROWS = np.zeros(0, _frame.TRUTH_ROW)
_FIXED_AHEAD = 4096
KEY = bytes(range(32))

CASES: dict[str, list[str]] = {
    "paper ndoab L7": ["--controller", "ndoab"],
    "realistic head L5 ndoab-lift": ["--controller", "ndoab-lift", "--preset", "realistic",
                                     "--encounter", "head", "--sea-state", "5"],
    "realistic head L5 ndoab-preview --preview": [
        "--controller", "ndoab-preview", "--preset", "realistic", "--encounter", "head",
        "--sea-state", "5", "--preview"],
}


def spec_of(words: list[str], duration_s: float) -> FlightSpec:
    spec = spec_from_args(build_parser().parse_args(["fly", *words]))
    return spec.with_(scenario=type(spec.scenario)(duration_s=duration_s))


def fly_serial(spec: FlightSpec) -> dict[str, Any]:
    """One flight through both sides' per-frame code, in memory (module doc)."""
    plant = Plant(spec.plant_config())
    config = plant.config
    frame_us = frame_period_us(config.sensor_rate_hz)
    vehicle = Vehicle(spec.param_set(), spec.scenario, frame_us * 1e-6)
    signing = LinkSigning(KEY)
    ep = PlantLinkEndpoint(vehicle, 1, 1, frame_us, LinkSigning(KEY))
    link = PlantLockstep(frame_us, 1, PLANT_COMPID, 1, session=5, signing=signing)
    core, ls, buf = plant.core, link.state, link.out
    datagram_len = ls["datagram_len"]
    key, sig, streams = link.key, link.sig, link.streams
    n_frames = int(round(spec.scenario.duration_s * config.sensor_rate_hz))
    ls["last_frame"] = n_frames
    opts = RunOptions(spec.scenario.duration_s, ("127.0.0.1", 1), signing_key=KEY)
    preview = _PreviewSender(plant, frame_us, opts) if config.preview is not None else None
    frame_step = fast_entry(_frame.frame_step, core, b"", ls, key, sig, streams, _NO_ROWS, buf)
    plant.ensure_frames(2 + _FIXED_AHEAD)
    fixed_ready = _FIXED_AHEAD
    _frame.frame_first(core, ls, 0, key, sig, buf)
    datagram = buf[:datagram_len[0]].tobytes()
    clock = time.perf_counter
    plant_s = autopilot_s = 0.0
    k = 0
    status = _frame.FRAME_NEXT
    cpu0, wall0 = time.process_time(), clock()
    while True:
        t0 = clock()
        scan = preview.at(k) if preview is not None else None
        t1 = clock()
        if scan is not None:  # handed over first: any revision's autopilot keeps it for
            ep.on_datagram(scan)  # its frame (the processes' order changes only the overlap)
        reply = ep.on_datagram(datagram)
        t2 = clock()
        assert reply is not None
        status = frame_step(core, reply, ls, key, sig, streams, _NO_ROWS, buf)
        if status >= 0 and status & _frame.ROWS_FULL:
            status -= _frame.ROWS_FULL
        if status == _frame.FRAME_NEXT:
            k += 1
            datagram = buf[:datagram_len[0]].tobytes()
            if k >= fixed_ready:
                plant.ensure_frames(k + 2 + _FIXED_AHEAD, from_frame=k)
                fixed_ready = k + _FIXED_AHEAD
        t3 = clock()
        plant_s += (t1 - t0) + (t3 - t2)
        autopilot_s += t2 - t1
        if status != _frame.FRAME_NEXT:
            break
    cpu, wall = time.process_time() - cpu0, clock() - wall0
    frames = k + 1
    return {"frames": frames, "status": int(status), "cpu_us_per_frame": 1e6 * cpu / frames,
            "wall_us_per_frame": 1e6 * wall / frames,
            "plant_us_per_frame": 1e6 * plant_s / frames,
            "autopilot_us_per_frame": 1e6 * autopilot_s / frames,
            "scans": None if preview is None else preview.scans,
            "scans_used": ep.preview.counters.scans,
            "scans_unused": ep.preview.counters.unused}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=200.0)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--hop-us", type=float, default=9.0,
                    help="round trip added per frame for the estimate (default 9 us)")
    ap.add_argument("--json", type=Path,
                    default=Path("benchmarks/results/lockstep_serial.json"))
    ap.add_argument("--only", default="", help="only the flights whose name contains this")
    args = ap.parse_args()
    specs = {name: spec_of(words, args.duration) for name, words in CASES.items()
             if args.only in name}
    for s in specs.values():
        fly_serial(s.with_(scenario=type(s.scenario)(duration_s=2.0)))
    runs: dict[str, list[dict[str, Any]]] = {name: [] for name in specs}
    load0 = os.getloadavg()
    for _ in range(args.rounds):
        for name, s in specs.items():
            runs[name].append(fly_serial(s))
    rows = []
    print("| flight | CPU us/frame | plant us | autopilot us | est. rtf_100hz idle | "
          "RTF per CPU s (no sockets) | scans used / unused |\n|---|---|---|---|---|---|---|")
    for name, rs in runs.items():
        cpu = statistics.median(r["cpu_us_per_frame"] for r in rs)
        pl = statistics.median(r["plant_us_per_frame"] for r in rs)
        au = statistics.median(r["autopilot_us_per_frame"] for r in rs)
        est = 1e6 / (100.0 * (cpu + args.hop_us))
        used = f"{rs[-1]['scans_used']} / {rs[-1]['scans_unused']}" if rs[-1]["scans"] else "-"
        print(f"| {name} | {cpu:.1f} | {pl:.1f} | {au:.1f} | {est:.0f} | "
              f"{1e6 / (100.0 * cpu):.0f} | {used} |")
        rows.append({"flight": name, "cpu_us_per_frame": cpu, "plant_us_per_frame": pl,
                     "autopilot_us_per_frame": au, "est_rtf_100hz_idle": est, "runs": rs})
    print(f"load average (1 min) at start / end: {load0[0]:.1f} / {os.getloadavg()[0]:.1f}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"duration_s": args.duration, "rounds": args.rounds,
                                     "hop_us": args.hop_us, "rows": rows,
                                     "loadavg_start": load0, "loadavg_end": os.getloadavg()},
                                    indent=2))


if __name__ == "__main__":
    main()
