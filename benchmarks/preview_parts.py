"""Where the preview flight's time goes: the in-process loop with the look-ahead's pieces
switched on one by one, CPU time a flight.

    .venv/bin/python benchmarks/preview_parts.py [--rounds 3] [--duration 708] \
        [--json benchmarks/results/preview_parts.json]

The flights (realistic preset, level 5, head seas, seed 0; ``gcs_tools.flight.loop.fly_frames``
with ``gcs fly``'s arguments): ndoab-lift without the sensor; ndoab-lift with the sensor's
scans stored by the predictor but never fitted (``fit_every`` beyond the flight); ndoab-lift
with the fits; ndoab-preview (the law on the model: issue 23's preview flight). Only the
last two are flights ``gcs fly`` makes (the second is a measurement device). The rounds are
interleaved; the table gives the median CPU seconds (``time.process_time``) and what each
piece adds.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # as the gcs entry points do

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from autopilot import preview
from autopilot.control import Controller
from autopilot.vehicle import LAW_FIELDS
from gcs_tools.commands import build_parser
from gcs_tools.commands.fly import spec_from_args
from gcs_tools.flight import FlightSpec
from gcs_tools.flight.loop import ROW, fly_frames, preview_run
from seaskim import wire
from sitl_plant.plant import Plant

_BASE = ["--preset", "realistic", "--encounter", "head", "--sea-state", "5", "--seed", "0"]
CASES: dict[str, tuple[list[str], bool]] = {
    # name: (gcs fly's flags, the fits on)
    "ndoab-lift, no sensor": (["--controller", "ndoab-lift"], True),
    "+ the scans (stored, never fitted)": (["--controller", "ndoab-lift", "--preview"], False),
    "+ the fits": (["--controller", "ndoab-lift", "--preview"], True),
    "ndoab-preview (the law on the model)": (["--controller", "ndoab-preview", "--preview"],
                                             True),
}


def cpu_of(spec: FlightSpec, fits: bool) -> float:
    """CPU seconds of ``fly_frames`` for ``spec`` (``gcs_tools.flight.fly``'s set-up)."""
    plant = Plant(spec.plant_config())
    ctrl = Controller(spec.param_set())
    cfg = plant.config
    frame_us = wire.frame_period_us(cfg.sensor_rate_hz)
    n = int(round(spec.scenario.duration_s * cfg.sensor_rate_hz))
    plant.ensure_frames(n + 1)
    ctl = ctrl.core()
    table, h0 = spec.scenario.reference().table()
    rec = np.empty(n + 1, ROW)
    law_cols = np.array([LAW_FIELDS.index(f) for f in ctrl.debug_fields if f in LAW_FIELDS],
                        dtype=np.int64)
    pv = preview_run(cfg.preview, cfg.sensor_rate_hz, plant.preview_rng, ctl)
    if not fits:
        pv = pv._replace(cfg=preview.PredictorParams(fit_every=n + 1).config())
    c0 = time.process_time()
    fly_frames(plant.core, ctl, table, h0, n, frame_us, frame_us * 1e-6, 1, law_cols, rec, pv)
    return time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=708.0)
    ap.add_argument("--json", type=Path, default=Path("benchmarks/results/preview_parts.json"))
    args = ap.parse_args()
    specs = {}
    for name, (words, fits) in CASES.items():
        s = spec_from_args(build_parser().parse_args(["fly", *_BASE, *words]))
        specs[name] = (s.with_(scenario=type(s.scenario)(duration_s=args.duration)), fits)
        cpu_of(s.with_(scenario=type(s.scenario)(duration_s=3.0)), fits)  # compile, warm
    cpus: dict[str, list[float]] = {name: [] for name in specs}
    load0 = os.getloadavg()
    for _ in range(args.rounds):
        for name, (s, fits) in specs.items():
            cpus[name].append(cpu_of(s, fits))
    print("| flight | CPU s (median) | adds |\n|---|---|---|")
    rows, before = [], None
    for name, v in cpus.items():
        med = statistics.median(v)
        adds = "" if before is None else f"{med - before:+.3f} s"
        print(f"| {name} | {med:.3f} | {adds} |")
        rows.append({"flight": name, "cpu_s": v, "median_cpu_s": med})
        before = med
    print(f"load average (1 min) at start / end: {load0[0]:.1f} / {os.getloadavg()[0]:.1f}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"rounds": args.rounds, "duration_s": args.duration,
                                     "rows": rows, "loadavg_start": load0,
                                     "loadavg_end": os.getloadavg()}, indent=2))


if __name__ == "__main__":
    main()
