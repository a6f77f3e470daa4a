"""In-process speed: real-time factor of a paper flight and microseconds per controller step.

    .venv/bin/python benchmarks/inprocess.py [--flights 3] [--json FILE]
    .venv/bin/python benchmarks/inprocess.py --controller ndoab-lift --preset realistic \
        --encounter head --sea-state 7 --json benchmarks/results/inprocess_ndoab-lift.json
    .venv/bin/python benchmarks/inprocess.py --controller ndoab-preview --preset realistic \
        --encounter head --sea-state 5 --preview --json benchmarks/results/inprocess_preview.json

The flight is what ``gcs fly`` flies with the same flags (seeds 0, 1, ...; by default the
paper's: ndoab, paper preset, level 7, fixed encounter). Prints a table and writes JSON with
keys ``rtf`` (median over flights) and ``controller_step_us`` (the same controller over that
flight's sea); goal RTF >= 3000 for the paper flight (issue 14: 708 s at 100 Hz in under 0.24 s),
>= 500 for the preview flight (issue 23: ``--preview``, the forward-looking sensor's scans and
the autopilot's prediction, flown by ndoab-preview). Beside the wall RTF, ``rtf_cpu``: the
simulated time over the process's CPU time in the flight (``time.process_time``), what the
flight costs when the machine is shared.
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

from autopilot.control import Controller
from autopilot.reference import PaperScenario
from gcs_tools.commands import build_parser
from gcs_tools.commands.fly import spec_from_args
from gcs_tools.flight import FlightSpec, fly
from seaskim import wire
from sitl_plant.plant import Plant


def flight_spec(args: argparse.Namespace, seed: int) -> FlightSpec:
    """The flight ``gcs fly`` makes of the benchmark's flags, with ``seed``."""
    words = ["fly", "--controller", args.controller, "--preset", args.preset,
             "--sea-state", str(args.sea_state), "--seed", str(seed),
             "--height-mode", args.height_mode]
    if args.preview:
        words += ["--preview"]
    if args.encounter:
        words += ["--encounter", args.encounter]
    return spec_from_args(build_parser().parse_args(words))


def controller_step_us(n: int = 70_800, spec: FlightSpec | None = None) -> float:
    """Time Controller.update alone over a recorded sensor sequence of ``spec``'s sea
    (default: the paper flight, level 7), the plant held at trim (open loop)."""
    spec = spec or FlightSpec()
    plant = Plant(spec.plant_config())
    sensors = []
    for k in range(2000):
        m = plant.measure()
        sensors.append(wire.decode_sensors(wire.sensor_wire(
            k * 10_000, m.radar_h_m, m.radar_hdot_m_s, m.x_m, m.h_cal_m, m.v_m_s, m.gamma_rad,
            m.theta_rad, m.q_rad_s)))
        plant.set_actuators(plant.trim.thrust_n, plant.trim.elevator_rad)
        plant.advance()
    ctrl = Controller(spec.param_set())
    ref = PaperScenario().reference()
    refs = [ref.at(s.t_s) for s in sensors]
    reps = n // len(sensors)
    t0 = time.perf_counter()
    for _ in range(reps):
        for s, r in zip(sensors, refs, strict=True):
            ctrl.update(s, r, 0.01)
    return 1e6 * (time.perf_counter() - t0) / (reps * len(sensors))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--flights", type=int, default=3)
    ap.add_argument("--json", type=Path, default=Path("benchmarks/results/inprocess.json"))
    ap.add_argument("--controller", default="ndoab")
    ap.add_argument("--preset", default="paper", choices=("paper", "realistic"))
    ap.add_argument("--encounter", default=None, help="fixed | head | following (gcs fly's)")
    ap.add_argument("--sea-state", type=int, default=7)
    ap.add_argument("--height-mode", default="follow", choices=("follow", "mean", "clearance"))
    ap.add_argument("--preview", action="store_true",
                    help="with the forward-looking sensor (gcs fly --preview)")
    args = ap.parse_args()
    walls = []
    cpus = []
    outcomes = []
    spec = flight_spec(args, 0)
    for i in range(args.flights):
        c0 = time.process_time()
        r = fly(flight_spec(args, i))
        cpus.append(time.process_time() - c0)
        walls.append(r.wall_time_s)
        outcomes.append(str(r.outcome))
    wall = statistics.median(walls)
    cpu = statistics.median(cpus)
    rtf = spec.scenario.duration_s / wall
    rtf_cpu = spec.scenario.duration_s / cpu
    step_us = controller_step_us(spec=spec)
    print("| metric | value |\n|---|---|")
    print(f"| flights ({spec.scenario.duration_s:g} s, 100 Hz, {spec.controller}, "
          f"{spec.preset} {spec.encounter} level {spec.sea_level}, {args.height_mode}"
          f"{', preview' if args.preview else ''}) | "
          f"{args.flights} ({', '.join(outcomes)}) |")
    print(f"| wall per flight, median (s) | {wall:.3f} |")
    print(f"| wall per flight, all (s) | {', '.join(f'{w:.3f}' for w in walls)} |")
    print(f"| CPU per flight, all (s) | {', '.join(f'{c:.3f}' for c in cpus)} |")
    print(f"| real-time factor (goal >= 3000 for the paper flight, >= 500 preview) | "
          f"{rtf:.0f} |")
    print(f"| real-time factor per CPU second | {rtf_cpu:.0f} |")
    print(f"| load average (1 min) at the end | {os.getloadavg()[0]:.1f} |")
    note = "; no scans fed: a preview law flies its fallback" if args.preview else ""
    print(f"| controller step (us{note}) | {step_us:.2f} |")
    print(f"| whole frame (us) | {1e6 * wall / 70_801:.2f} |")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"rtf": rtf, "rtf_cpu": rtf_cpu,
                                     "controller_step_us": step_us,
                                     "wall_s": walls, "cpu_s": cpus,
                                     "loadavg": os.getloadavg(), "preview": args.preview,
                                     "frame_us": 1e6 * wall / 70_801,
                                     "flight": spec.key(), "height_mode": args.height_mode,
                                     "outcomes": outcomes}, indent=2))


if __name__ == "__main__":
    main()
