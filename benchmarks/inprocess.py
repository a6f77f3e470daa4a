"""In-process speed: real-time factor of a paper flight and microseconds per controller step.

    .venv/bin/python benchmarks/inprocess.py [--flights 3] [--json FILE]

Prints a table and writes JSON with keys ``rtf`` (median over flights) and
``controller_step_us``; goal RTF >= 500 (a 708 s flight at 100 Hz in under 1.5 s).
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
from autopilot.params import ParamSet, for_paper
from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly
from seaskim import wire
from sitl_plant.plant import Plant


def controller_step_us(n: int = 70_800) -> float:
    """Time Controller.update alone over a recorded level-7 sensor sequence."""
    spec = FlightSpec()
    plant = Plant(spec.plant_config())
    sensors = []
    for k in range(2000):
        m = plant.measure()
        sensors.append(wire.decode_sensors(wire.sensor_wire(
            k * 10_000, m.radar_h_m, m.radar_hdot_m_s, m.x_m, m.h_cal_m, m.v_m_s, m.gamma_rad,
            m.theta_rad, m.q_rad_s)))
        plant.set_actuators(plant.trim.thrust_n, plant.trim.elevator_rad)
        plant.advance()
    ctrl = Controller(ParamSet(for_paper("ndoab", 7)))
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
    args = ap.parse_args()
    walls = []
    for i in range(args.flights):
        r = fly(FlightSpec(seed=i))
        walls.append(r.wall_time_s)
    wall = statistics.median(walls)
    rtf = 708.0 / wall
    step_us = controller_step_us()
    print("| metric | value |\n|---|---|")
    print(f"| flights (708 s, 100 Hz, NDOAB, level 7) | {args.flights} |")
    print(f"| wall per flight, median (s) | {wall:.3f} |")
    print(f"| wall per flight, all (s) | {', '.join(f'{w:.3f}' for w in walls)} |")
    print(f"| real-time factor (goal >= 500) | {rtf:.0f} |")
    print(f"| controller step (us) | {step_us:.2f} |")
    print(f"| whole frame (us) | {1e6 * wall / 70_801:.2f} |")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"rtf": rtf, "controller_step_us": step_us,
                                     "wall_s": walls, "frame_us": 1e6 * wall / 70_801},
                                    indent=2))


if __name__ == "__main__":
    main()
