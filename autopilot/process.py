"""The ``autopilot`` process loop: the plant-link socket around Vehicle/PlantLinkEndpoint."""

from __future__ import annotations

import json
import selectors
import signal
import socket
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from types import FrameType
from typing import TextIO

from autopilot.vehicle import DEBUG_COLUMNS, PlantLinkEndpoint, Vehicle
from seaskim.records import RecordWriter

EXIT_OK, EXIT_USAGE, EXIT_LINK_LOST = 0, 2, 3


@dataclass(frozen=True)
class ProcessOptions:
    plant_bind: tuple[str, int] = ("127.0.0.1", 0)
    sysid: int = 1
    plant_timeout_s: float = 0.5
    exit_on_link_loss: bool = False
    out_dir: Path | None = None


class _Stop(Exception):
    pass


def _on_signal(signum: int, frame: FrameType | None) -> None:
    raise _Stop(signal.Signals(signum).name)


def run(vehicle: Vehicle, frame_us: int, opts: ProcessOptions, log: TextIO = sys.stderr) -> int:
    """Serve the plant link until stopped (SIGTERM/SIGINT) or, optionally, link loss."""
    signal.signal(signal.SIGTERM, _on_signal)
    signal.signal(signal.SIGINT, _on_signal)
    endpoint = PlantLinkEndpoint(vehicle, opts.sysid, 1, frame_us)
    plant_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    plant_sock.bind(opts.plant_bind)
    plant_sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    plant_sock.setblocking(False)
    sel = selectors.DefaultSelector()
    sel.register(plant_sock, selectors.EVENT_READ)
    debug = None
    if opts.out_dir is not None:
        debug = RecordWriter(opts.out_dir / "autopilot_debug", DEBUG_COLUMNS,
                             meta={"controller": vehicle.params.controller,
                                   "params": dict(vehicle.params)})
    host, port = plant_sock.getsockname()
    print(f"READY plant_link={host}:{port}", flush=True)
    print(f"autopilot: controller {vehicle.params.controller}, plant link on {host}:{port}",
          file=log, flush=True)
    code = EXIT_OK
    last_plant = None  # monotonic time of the last valid plant datagram
    link_lost = False
    recv, sendto = plant_sock.recvfrom, plant_sock.sendto
    try:
        while True:
            events = sel.select(0.1)
            now = time.monotonic()
            if not events:
                if last_plant is not None and not link_lost and \
                        now - last_plant > opts.plant_timeout_s:
                    link_lost = True
                    print(f"autopilot: LINK LOST: no data from the plant for "
                          f"{now - last_plant:.2f} s (last stamp "
                          f"{endpoint.last_stamp_us / 1e6:.2f} s)", file=log, flush=True)
                    if opts.exit_on_link_loss:
                        code = EXIT_LINK_LOST
                        break
                continue
            while True:
                try:
                    data, addr = recv(65535)
                except BlockingIOError:
                    break
                steps_before = endpoint.stats.steps
                reply = endpoint.on_datagram(data)
                if reply is None:
                    continue
                sendto(reply, addr)
                last_plant = time.monotonic()
                if link_lost:
                    link_lost = False
                    print("autopilot: plant link back", file=log, flush=True)
                if debug is not None and endpoint.stats.steps != steps_before and vehicle.last:
                    _, cmd, d = vehicle.last
                    s = vehicle.last[0]
                    debug.append((endpoint.last_stamp_us, s.h_m, s.hdot_m_s, d.h_d_m,
                                  d.hdot_d_m_s, d.theta_d_rad, d.e_h_m, d.e_2u_m_s, d.e_th_rad,
                                  d.e_2d_rad_s, d.d_hat_m_s2, d.ndo_gain, d.lyap_ctrl,
                                  cmd.thrust_n, cmd.elevator_rad, d.thrust_unsat_n,
                                  d.elevator_unsat_rad))
    except _Stop as e:
        print(f"autopilot: stopped by {e.args[0]}", file=log, flush=True)
    finally:
        if debug is not None:
            debug.close()
        plant_sock.close()
    if opts.out_dir is not None:
        st = endpoint.stats
        (opts.out_dir / "autopilot_summary.json").write_text(json.dumps({
            "steps": st.steps, "duplicates": st.duplicates, "resets": st.resets, "stale": st.stale,
            "gaps": st.gaps, "dropped_datagrams": st.counters.dropped,
            "link_counters": asdict(st.counters), "link_lost": link_lost}, indent=2))
    return code
