"""The ``autopilot`` process loop: the plant-link socket around Vehicle/PlantLinkEndpoint."""

from __future__ import annotations

import json
import selectors
import socket
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TextIO, cast

from autopilot.failsafes import rejected_summary
from autopilot.gcs_link import GcsLink
from autopilot.gcs_routes import Routed
from autopilot.laws import LAWS
from autopilot.params import ParamSet, for_paper
from autopilot.preview import warm_predictor
from autopilot.reference import PaperScenario
from autopilot.vehicle import DEBUG_COLUMNS, PlantLinkEndpoint, Vehicle, failsafe_summary
from seaskim.compile_progress import CompileSteps
from seaskim.outcomes import ExitCode
from seaskim.procutil import EXIT_OUTPUT, STOP, write_text_atomic
from seaskim.records import RecordWriteError, RecordWriter
from seaskim.wire import LinkSigning, warm_up

EXIT_OK, EXIT_USAGE, EXIT_LINK_LOST = ExitCode.OK, ExitCode.USAGE, ExitCode.LINK_LOST

GCS_PEER_CAP = 8
"""Most ground stations (besides the --gcs-target ones) that get telemetry at once."""
GCS_PEER_TTL_S = 30.0
"""A ground station silent this long is forgotten."""
GCS_BATCH = 8
"""Most GCS datagrams handled per loop turn: the plant link is served first, every turn."""
GCS_POLL_TURNS = 16
"""While spinning on the plant link, the GCS socket is polled every this many empty turns
(~1 us each): a ground station waits at most ~20 us longer than with select."""


SPIN_DEFAULT_S = 300e-6
"""Default busy-wait window (``--spin``): in lockstep the next frame follows the reply within
~30 us on an idle core; past this the process sleeps in select, handing the CPU to the plant
when the cores are oversubscribed."""


@dataclass(frozen=True)
class ProcessOptions:
    plant_bind: tuple[str, int] = ("127.0.0.1", 0)
    gcs_bind: tuple[str, int] | None = ("127.0.0.1", 14555)
    gcs_port_fallback: bool = False  # bind a free port when gcs_bind's is taken
    spin_s: float = 0.0  # poll the plant link while its last datagram is this recent
    gcs_targets: tuple[tuple[str, int], ...] = (("127.0.0.1", 14550),)
    signing_key: bytes | None = None
    sysid: int = 1
    plant_timeout_s: float = 0.5
    exit_on_link_loss: bool = False
    out_dir: Path | None = None
    plant_signing_key: bytes | None = None  # plant-link signing (per flight, from gcs sim)


class PeerTable:
    """Where GCS-link frames go: the fixed ``--gcs-target`` addresses, plus at most ``cap``
    addresses that sent to the vehicle in the last ``ttl_s`` seconds. When the table is full a
    new source is not added (``refused``): it still gets the replies to what it sent, but no
    streams, so a flood from many ports neither evicts the ground stations already there nor
    multiplies the vehicle's sends."""

    def __init__(self, fixed: list[tuple[str, int]], cap: int = GCS_PEER_CAP,
                 ttl_s: float = GCS_PEER_TTL_S) -> None:
        self.fixed = list(dict.fromkeys(fixed))
        self.cap, self.ttl_s = cap, ttl_s
        self.seen_at: dict[tuple[str, int], float] = {}
        self.refused = 0

    def saw(self, addr: tuple[str, int], now: float) -> bool:
        """Note a datagram from ``addr``; True if it is (now) a peer."""
        if addr in self.fixed:
            return True
        if addr in self.seen_at or len(self.seen_at) < self.cap:
            self.seen_at[addr] = now
            return True
        self.refused += 1
        return False

    def expire(self, now: float) -> list[tuple[str, int]]:
        """Forget the sources silent for ``ttl_s``; the addresses forgotten."""
        gone = [addr for addr, t in self.seen_at.items() if now - t > self.ttl_s]
        for addr in gone:
            del self.seen_at[addr]
        return gone

    def addresses(self) -> list[tuple[str, int]]:
        return self.fixed + [a for a in self.seen_at if a not in self.fixed]


def _warm_link(vehicle: Vehicle, steps: CompileSteps) -> None:
    """Compile (or load from numba's cache) the link's codec and the reference before READY:
    the first frame of a fresh install must not wait for the compiler and time out."""
    with steps.step("the link codec and the reference"):
        warm_up()
        vehicle.reference.at(0.0)
        warm_predictor()


def _rejected(vehicle: Vehicle) -> tuple[int, float]:
    """The radar returns the controller judged unhealthy (``s.fs``), and the first's time."""
    fs = vehicle.controller.core()["s"][0]["fs"]
    return int(fs["rejected"]), float(fs["first_rejected_s"])


def compile_ahead(steps: CompileSteps) -> None:
    """What the autopilot's start compiles, done on a throwaway vehicle (``gcs warm``: numba's
    cache then holds it and a first start loads instead of compiling)."""
    with steps.step("the controller"):
        vehicle = Vehicle(ParamSet(for_paper("ndoab", 7)), PaperScenario(), 0.01)
    with steps.step("the plant link's frame"):
        for signing in (None, LinkSigning(bytes(32))):
            PlantLinkEndpoint(vehicle, 1, 1, 10_000, signing)
    _warm_link(vehicle, steps)


def run(vehicle: Vehicle, frame_us: int, opts: ProcessOptions, log: TextIO | None = None,
        steps: CompileSteps | None = None) -> int:
    """Serve the plant link until stopped (SIGTERM/SIGINT/SIGHUP), an output write failure or,
    optionally, link loss (docs/architecture.md, "Failure behaviour"). ``steps``: the
    warm-up's progress reporter (``__main__`` has compiled the controller under it)."""
    log = sys.stderr if log is None else log  # at call time: stderr may have been replaced
    steps = CompileSteps("autopilot", 2, log) if steps is None else steps
    stop = STOP.install()  # a signal only sets the flag; the step in progress completes
    signing = LinkSigning(opts.plant_signing_key) if opts.plant_signing_key else None
    with steps.step("the plant link's frame"):
        endpoint = PlantLinkEndpoint(vehicle, opts.sysid, 1, frame_us, signing)
    plant_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        plant_sock.bind(opts.plant_bind)
    except OSError as e:
        plant_sock.close()
        print(f"autopilot: error: cannot bind the plant link to {opts.plant_bind[0]}:"
              f"{opts.plant_bind[1]}: {e} (use --bind HOST:PORT)", file=log, flush=True)
        return EXIT_USAGE
    gcs = GcsLink(vehicle, opts.sysid, 1, opts.signing_key)
    gcs_sock = None
    if opts.gcs_bind is not None:
        gcs_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            try:
                gcs_sock.bind(opts.gcs_bind)
            except OSError as e:
                if not opts.gcs_port_fallback:
                    raise
                print(f"autopilot: GCS port {opts.gcs_bind[1]} busy ({e.strerror}); using a "
                      "free port instead", file=log, flush=True)
                gcs_sock.bind((opts.gcs_bind[0], 0))
        except OSError as e:
            print(f"autopilot: error: cannot bind the GCS link to "
                  f"{opts.gcs_bind[0]}:{opts.gcs_bind[1]}: {e} (use --gcs-bind HOST:PORT)",
                  file=log, flush=True)
            plant_sock.close()
            return EXIT_USAGE
        gcs_sock.setblocking(False)
    try:  # resolved once: a misspelt --gcs-target is a usage error, not a silent void
        targets = [(str(socket.getaddrinfo(h, port, socket.AF_INET, socket.SOCK_DGRAM)[0][4][0]),
                    port) for h, port in opts.gcs_targets]
    except OSError as e:
        print(f"autopilot: error: cannot resolve --gcs-target {opts.gcs_targets}: {e}",
              file=log, flush=True)
        plant_sock.close()
        if gcs_sock is not None:
            gcs_sock.close()
        return EXIT_USAGE
    peers = PeerTable(targets)
    plant_sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    plant_sock.setblocking(False)
    sel = selectors.DefaultSelector()
    sel.register(plant_sock, selectors.EVENT_READ, "plant")
    if gcs_sock is not None:
        sel.register(gcs_sock, selectors.EVENT_READ, "gcs")

    def gcs_send(frames: Sequence[bytes], addrs: Iterable[tuple[str, int]]) -> None:
        if gcs_sock is None or not frames:
            return
        data = b"".join(frames)
        for addr in addrs:
            try:
                gcs_sock.sendto(data, addr)
            except OSError:
                pass  # nobody listening there (ICMP unreachable): keep going

    def gcs_routed(routes: list[Routed]) -> None:
        """Broadcast to the peers (less those with their own rate), or to one station; a
        source the full table refused gets only the replies to what it sent."""
        for r in routes:
            gcs_send(r.frames, [a for a in peers.addresses() if a not in r.exclude]
                     if r.to is None else [cast(tuple[str, int], r.to)])

    def gcs_service(now: float) -> None:
        """Telemetry due now, and forget ground stations silent for GCS_PEER_TTL_S."""
        gcs_routed(gcs.routed_telemetry(now))
        for addr in peers.expire(now):
            gcs.forget(addr)
        while gcs.log:
            print(f"autopilot: {gcs.log.pop(0)}", file=log, flush=True)
    debug = None
    try:
        if opts.out_dir is not None:
            debug = RecordWriter(opts.out_dir / "autopilot_debug", DEBUG_COLUMNS,
                                 meta={"controller": vehicle.params.controller,
                                       "params": dict(vehicle.params),
                                       "law_fields": {name: list(cls.debug_fields)
                                                      for name, cls in LAWS.items()}})
    except RecordWriteError as e:
        print(f"autopilot: error: {e}", file=log, flush=True)
        plant_sock.close()
        if gcs_sock is not None:
            gcs_sock.close()
        return EXIT_OUTPUT
    # compile (or load from numba's cache) the link's codec and the reference before READY:
    # the first frame of a fresh install must not wait for the compiler and time out
    if not stop:  # a signal during a compile: no more steps, and no READY (exit 0 below)
        _warm_link(vehicle, steps)
    steps.finish()
    host, port = plant_sock.getsockname()
    gcs_addr = "none"
    if gcs_sock is not None:
        gcs_addr = "{}:{}".format(*gcs_sock.getsockname())
    if not stop:
        print(f"READY plant_link={host}:{port} gcs_link={gcs_addr}", flush=True)
        print(f"autopilot: controller {vehicle.params.controller}, plant link on {host}:{port}"
              + (", signed" if signing else ""), file=log, flush=True)
    code = EXIT_OK
    cpu0 = time.process_time()  # the loop's CPU time, for the summary (benchmarks)
    last_plant = None  # monotonic time of the last valid plant datagram
    link_lost = False
    plant_peer: tuple[str, int] | None = None  # the plant, once its first frame decoded
    foreign = 0  # plant-port datagrams from another address than the plant's
    write_error: RecordWriteError | None = None
    recv, send = plant_sock.recvfrom, plant_sock.send
    next_telemetry = 0.0

    def serve_gcs(now: float) -> None:
        """At most GCS_BATCH datagrams from ground stations (the rest waits a turn)."""
        assert gcs_sock is not None
        for _ in range(GCS_BATCH):
            try:
                data, addr = gcs_sock.recvfrom(65535)
            except (BlockingIOError, ConnectionRefusedError):
                return
            peers.saw(addr, now)
            # the replies to the one who asked; a PARAM_SET's PARAM_VALUE to the others too
            gcs_routed(gcs.on_datagram_routed(data, now, addr))

    def serve_plant(first: tuple[bytes, tuple[str, int]] | None = None) -> None:
        """``first`` (a datagram already received) and whatever else the plant socket holds,
        until a telemetry turn is due."""
        nonlocal plant_peer, foreign, last_plant, link_lost
        while True:
            if first is not None:
                data, addr = first
                first = None
            else:
                try:
                    data, addr = recv(65535)
                except (BlockingIOError, ConnectionRefusedError):
                    return
            if plant_peer is not None and addr != plant_peer:
                foreign += 1  # queued before the socket was connected
                continue
            reply = endpoint.on_datagram(data)
            if reply is None:
                continue
            if plant_peer is None:  # bind to this plant: the kernel drops the rest
                plant_peer = addr
                plant_sock.connect(addr)
            try:
                send(reply)
            except ConnectionRefusedError:
                pass  # the plant's port is gone: the link-loss rules decide
            last_plant = time.monotonic()
            if link_lost:
                link_lost = False
                print("autopilot: plant link back", file=log, flush=True)
            if debug is not None and endpoint.stepped:
                debug.append_array(vehicle.debug_row)
            if last_plant >= next_telemetry:
                return  # let telemetry and the GCS link run between plant frames

    def spin_for_plant(until: float) -> tuple[bytes, tuple[str, int]] | None:
        """Lockstep traffic: poll the plant socket itself until ``until`` (a wake-up from
        select costs ~35 us, a selector poll ~2-3 us a turn), the GCS socket every
        GCS_POLL_TURNS turns; the plant datagram that came, or None."""
        turns = 0
        monotonic = time.monotonic
        while True:
            try:
                return recv(65535)
            except (BlockingIOError, ConnectionRefusedError):
                pass
            turns += 1
            if turns % GCS_POLL_TURNS == 0:
                if gcs_sock is not None:
                    serve_gcs(monotonic())
                if stop:
                    return None
            if monotonic() >= until:
                return None

    try:
        while not stop:
            now = time.monotonic()
            if now >= next_telemetry:
                gcs_service(now)
                next_telemetry = now + 0.02  # streams are scheduled inside at their rates
            if opts.spin_s > 0.0 and last_plant is not None and now - last_plant < opts.spin_s:
                got = spin_for_plant(min(next_telemetry, last_plant + opts.spin_s))
                if got is not None:
                    serve_plant(got)
                continue
            events = sel.select(max(0.0, min(0.1, next_telemetry - now)))
            if stop:  # stopped while waiting (gcs sim's stop after the flight): not a loss
                break
            now = time.monotonic()
            if last_plant is not None and not link_lost and \
                    now - last_plant > opts.plant_timeout_s:
                link_lost = True
                text = (f"LINK LOST: no data from the plant for {now - last_plant:.2f} s "
                        f"(last stamp {endpoint.last_stamp_us / 1e6:.2f} s)")
                print(f"autopilot: {text}", file=log, flush=True)
                gcs.statustext("plant link lost", 2)
                if opts.exit_on_link_loss:
                    code = EXIT_LINK_LOST
                    break
                if plant_peer is not None:  # a new plant (another port) may take over
                    plant_peer = None
                    plant_sock.connect(("0.0.0.0", 0))  # dissolves the association (Linux)
            if len(events) > 1 and events[0][0].data != "plant":
                events.reverse()  # the plant link first, every turn
            for key, _ in events:
                if key.data == "gcs":
                    serve_gcs(now)
                else:
                    serve_plant()
        if stop:
            print(f"autopilot: stopped by {stop.signame}", file=log, flush=True)
    except RecordWriteError as e:
        write_error, code = e, EXIT_OUTPUT
    finally:
        if debug is not None:
            try:
                debug.close()
            except RecordWriteError as e:
                if write_error is None:
                    write_error, code = e, EXIT_OUTPUT
        plant_sock.close()
        if gcs_sock is not None:
            gcs_routed(gcs.routed_telemetry(time.monotonic()))
            gcs_sock.close()
    if opts.out_dir is not None:
        st = endpoint.stats
        path = opts.out_dir / "autopilot_summary.json"
        try:
            write_text_atomic(path, json.dumps({
                "steps": st.steps, "duplicates": st.duplicates, "resets": st.resets,
                "stale": st.stale, "gaps": st.gaps, "dropped_datagrams": st.counters.dropped,
                "link_counters": asdict(st.counters), "link_lost": link_lost,
                "foreign_source": foreign, "plant_signing": signing is not None,
                "preview_counters": asdict(endpoint.preview.counters),
                "cpu_time_s": time.process_time() - cpu0,
                "gcs_counters": asdict(gcs.counters), "gcs_peers_refused": peers.refused,
                "final_mode": vehicle.mode, "radar": vehicle.controller.radar.counts(),
                **failsafe_summary(vehicle.failsafe_log),
                **rejected_summary(*_rejected(vehicle)),
                "signing": {"enabled": gcs.signing, "good": gcs.mav.signing.goodsig_count,
                            "bad_signature": gcs.mav.signing.badsig_count,
                            "rejected": gcs.mav.signing.reject_count}}, indent=2))
        except OSError as e:
            if write_error is None:
                write_error, code = RecordWriteError(path, e), EXIT_OUTPUT
    if write_error is not None:
        print(f"autopilot: error: {write_error} (exit {int(EXIT_OUTPUT)}; the records written so "
              "far stay readable)", file=log, flush=True)
    return code
