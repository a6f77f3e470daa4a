"""Two-process lockstep speed, measured side by side with the raw UDP floor in one run.

    .venv/bin/python benchmarks/lockstep.py [--duration 708] [--json FILE]
    .venv/bin/python benchmarks/lockstep.py --controller ndoab-lift --preset realistic \
        --encounter head --sea-state 7 --json benchmarks/results/lockstep_ndoab-lift.json
    .venv/bin/python benchmarks/lockstep.py --controller ndoab-preview --preset realistic \
        --encounter head --sea-state 5 --preview --json benchmarks/results/lockstep_preview.json

The flights are ``gcs sim`` with these flags (default: the paper flight, ndoab, level 7).

- ``udp_floor_us``: median round trip of a 300-byte datagram between two Python processes
  (blocking stdlib sockets on 127.0.0.1); ``udp_floor_spin_us`` the same with both sides
  busy-waiting on non-blocking sockets, which is how the SITL waits in lockstep.
- ``exchange_us``: mean wall time, seen by the plant, from sending a frame's sensors to having
  the autopilot's reply (both codecs, the controller, two UDP hops).
- ``rtf_100hz``: real-time factor of the paper flight through `gcs sim` (100 Hz physics and
  control); ``rtf_1khz_physics``: the same with 1 kHz physics, 100 Hz control.
- ``cpu_*``: CPU seconds of each flight: the plant's and the autopilot's loops (their
  summaries' ``cpu_time_s``) and the whole ``gcs sim`` command with its children, start-up
  included (``RUSAGE_CHILDREN``); ``rtf_100hz_per_cpu_s`` the simulated time over the
  busier loop's CPU time (both sides spin while they wait for each other, so on an idle
  machine it is near the wall RTF; on a shared one the gap is the wait for a core).
Goals (issue 14): rtf_100hz >= 250, exchange_us <= 3 x udp_floor_spin_us; with
``--preview`` (issue 23: the forward-looking sensor's DEBUG_FLOAT_ARRAY on the plant link,
ndoab-preview) rtf_100hz >= 150.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import resource
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any


def _recv(s: socket.socket, spin: bool) -> tuple[bytes, tuple[str, int]]:
    while True:
        try:
            return s.recvfrom(2048)
        except BlockingIOError:
            continue


def _echo(port_q: mp.Queue, n: int, spin: bool) -> None:  # type: ignore[type-arg]
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.setblocking(not spin)
    port_q.put(s.getsockname()[1])
    for _ in range(n):
        data, addr = _recv(s, spin)
        s.sendto(data, addr)


def udp_floor_us(n: int = 20_000, spin: bool = False) -> float:
    """Median round trip of a 300-byte datagram between two Python processes; ``spin``:
    both busy-wait on non-blocking sockets (as the SITL does in lockstep) instead of
    sleeping in recv."""
    q: mp.Queue = mp.Queue()  # type: ignore[type-arg]
    p = mp.Process(target=_echo, args=(q, n, spin))
    p.start()
    port = q.get()
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setblocking(not spin)
    payload = bytes(300)
    rtts = []
    for _ in range(n):
        t0 = time.perf_counter()
        s.sendto(payload, ("127.0.0.1", port))
        _recv(s, spin)
        rtts.append(time.perf_counter() - t0)
    p.join()
    return 1e6 * statistics.median(rtts)


def sim(duration_s: float, physics_rate_hz: float, flags: Sequence[str] = ()
        ) -> dict[str, Any]:
    """One ``gcs sim`` flight (``flags`` pick the controller and sea; ``--rerun`` at its
    default, as the earlier measurements)."""
    with tempfile.TemporaryDirectory() as d:
        ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        r = subprocess.run([sys.executable, "-m", "gcs_tools", "sim", "--quiet", "--out", d,
                            "--duration", str(duration_s), "--physics-rate",
                            str(physics_rate_hz), *flags],
                           stdout=subprocess.DEVNULL)
        ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if r.returncode not in (0, 4):  # 4: the flight ended early (impact, envelope, ...)
            raise SystemExit(f"gcs sim failed with exit {r.returncode}")
        summary = json.loads((Path(d) / "summary.json").read_text())
        plant = json.loads((Path(d) / "plant_summary.json").read_text())
        autopilot = json.loads((Path(d) / "autopilot_summary.json").read_text())
    cpu_plant = plant.get("cpu_time_s", math.nan)
    cpu_ap = autopilot.get("cpu_time_s", math.nan)
    return {"rtf": summary["rtf"], "exchange_us": plant["exchange_us_mean"],
            "sim_time_s": plant["sim_time_s"], "cpu_plant_s": cpu_plant,
            "cpu_autopilot_s": cpu_ap,
            "cpu_command_s": (ru1.ru_utime + ru1.ru_stime) - (ru0.ru_utime + ru0.ru_stime),
            "rtf_per_cpu_s": plant["sim_time_s"] / max(cpu_plant, cpu_ap),
            "preview": plant.get("preview"), "preview_counters": autopilot.get(
                "preview_counters"),
            "exchange_us_quantiles": plant.get("exchange_us_quantiles"),
            "wall_s": summary["wall_time_s"], "retransmits": summary["retransmits"],
            "outcome": summary.get("outcome")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=708.0)
    ap.add_argument("--json", type=Path, default=Path("benchmarks/results/lockstep.json"))
    ap.add_argument("--controller", default="ndoab")
    ap.add_argument("--preset", default="paper", choices=("paper", "realistic"))
    ap.add_argument("--encounter", default=None, help="fixed | head | following (gcs sim's)")
    ap.add_argument("--sea-state", type=int, default=7)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--height-mode", default="follow", choices=("follow", "mean", "clearance"))
    ap.add_argument("--preview", action="store_true",
                    help="with the forward-looking sensor (gcs sim --preview)")
    ap.add_argument("--flights", type=int, default=1,
                    help="100 Hz flights (their median RTF; default 1)")
    ap.add_argument("--no-1khz", action="store_true", help="skip the 1 kHz physics flight")
    args = ap.parse_args()
    flags = ["--controller", args.controller, "--preset", args.preset, "--sea-state",
             str(args.sea_state), "--seed", str(args.seed), "--height-mode", args.height_mode]
    if args.encounter:
        flags += ["--encounter", args.encounter]
    if args.preview:
        flags += ["--preview"]
    load0 = os.getloadavg()
    floor = udp_floor_us()
    spin_floor = udp_floor_us(spin=True)
    runs = [sim(args.duration, 100.0, flags) for _ in range(args.flights)]
    r100 = sorted(runs, key=lambda r: r["rtf"])[len(runs) // 2]
    r1k = (None if args.no_1khz else sim(args.duration, 1000.0, flags))
    floor_after = udp_floor_us()
    result = {"udp_floor_us": statistics.mean([floor, floor_after]),
              "udp_floor_spin_us": spin_floor,
              "exchange_us": r100["exchange_us"], "rtf_100hz": r100["rtf"],
              "exchange_us_quantiles": r100["exchange_us_quantiles"],
              "rtf_1khz_physics": r1k and r1k["rtf"], "exchange_over_floor": 0.0,
              "sim_wall_s_100hz": r100["wall_s"], "sim_wall_s_1khz": r1k and r1k["wall_s"],
              "retransmits_100hz": r100["retransmits"], "duration_s": args.duration,
              "udp_floor_us_before_after": [floor, floor_after], "flags": flags,
              "outcome_100hz": r100["outcome"], "outcome_1khz": r1k and r1k["outcome"],
              "rtf_100hz_per_cpu_s": r100["rtf_per_cpu_s"],
              "cpu_plant_s_100hz": r100["cpu_plant_s"],
              "cpu_autopilot_s_100hz": r100["cpu_autopilot_s"],
              "cpu_command_s_100hz": r100["cpu_command_s"],
              "runs_100hz": runs, "loadavg_start": load0, "loadavg_end": os.getloadavg()}
    result["exchange_over_floor"] = result["exchange_us"] / result["udp_floor_us"]
    result["exchange_over_spin_floor"] = result["exchange_us"] / spin_floor
    print("| metric | value | goal |\n|---|---|---|")
    print(f"| udp_floor_us (median RTT, 2 processes) | {result['udp_floor_us']:.1f} | |")
    print(f"| exchange_us (plant send -> reply) | {result['exchange_us']:.1f} | "
          f"<= {4 * result['udp_floor_us']:.1f} |")
    print(f"| exchange / floor | {result['exchange_over_floor']:.2f} | <= 4 |")
    q = result["exchange_us_quantiles"] or {}
    print(f"| exchange_us p50 / p90 / p99 | {q.get('p50')} / {q.get('p90')} / {q.get('p99')} |"
          " |")
    print(f"| udp_floor_spin_us (both busy-wait, as the SITL) | {spin_floor:.1f} | |")
    print(f"| exchange / spin floor | {result['exchange_over_spin_floor']:.2f} | <= 3 |")
    print(f"| rtf_100hz | {result['rtf_100hz']:.0f} | "
          f"{'>= 150 (preview)' if args.preview else '>= 250'} |")
    if len(runs) > 1:
        all_rtf = ", ".join(f"{r['rtf']:.0f}" for r in runs)
        print(f"| rtf_100hz, all flights | {all_rtf} | |")
    print(f"| rtf_100hz per CPU second (busier loop) | {r100['rtf_per_cpu_s']:.0f} | |")
    print(f"| CPU s: plant loop / autopilot loop / whole command | {r100['cpu_plant_s']:.2f} / "
          f"{r100['cpu_autopilot_s']:.2f} / {r100['cpu_command_s']:.2f} | |")
    if r1k is not None:
        print(f"| rtf_1khz_physics | {r1k['rtf']:.0f} | |")
    print(f"| load average (1 min) at start / end | {load0[0]:.1f} / "
          f"{os.getloadavg()[0]:.1f} | |")
    print(f"| retransmits (100 Hz run) | {result['retransmits_100hz']} | |")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
