"""The ``sitl-plant`` process loop: sockets, pacing, logging around Plant and PlantLockstep."""

from __future__ import annotations

import json
import math
import secrets
import select
import socket
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TextIO

import numpy as np
from numpy.typing import NDArray
from pymavlink.dialects.v20 import common as mavlink

from seaskim._jit import fast_entry
from seaskim.compile_progress import CompileSteps
from seaskim.linkfaults import LinkFaults
from seaskim.outcomes import ExitCode, Outcome
from seaskim.preview_wire import PreviewCodec
from seaskim.procutil import EXIT_OUTPUT, STOP, write_text_atomic
from seaskim.records import RecordWriteError, RecordWriter
from seaskim.tlog import TlogWriter
from seaskim.wire import LinkSigning, actuator_wire, encode_actuators, frame_period_us, warm_up
from sitl_plant import _frame
from sitl_plant.lockstep import PlantLockstep
from sitl_plant.plant import Plant, PlantConfig

TRUTH_COLUMNS = _frame.TRUTH_COLUMNS  # the compiled frame writes the rows (sitl_plant/_frame.py)
ROW_BLOCK = 256
"""Truth rows the compiled frame fills before they are written out (as many as the record
file's flush waits for)."""
ROWS_EVERY_S = 0.5
"""Wall time after which a part-filled block of truth rows is written out anyway (the record
file's own flush interval: a killed plant loses no more rows than before)."""
_NO_ROWS = np.zeros(0, _frame.TRUTH_ROW)
_FIXED_AHEAD = 4096
"""Frames of the fixed-point wave precomputed ahead of the frame in flight."""
PLANT_COMPID = mavlink.MAV_COMP_ID_USER1
"""Component id of the simulator on the plant link (the autopilot is component 1)."""

EXIT_OK, EXIT_USAGE, EXIT_LINK_LOST, EXIT_IMPACT, EXIT_DIVERGED = (  # the shared table
    ExitCode.OK, ExitCode.USAGE, ExitCode.LINK_LOST, ExitCode.IMPACT, ExitCode.DIVERGED)


STARTUP_TIMEOUT_S = 120.0
"""``sitl-plant``'s default wait for the autopilot's first reply (s): a cold-started autopilot
compiles for tens of seconds before it answers (issue 19)."""


@dataclass(frozen=True)
class RunOptions:
    duration_s: float
    autopilot_addr: tuple[str, int]
    bind_addr: tuple[str, int] = ("127.0.0.1", 0)
    speed: float | None = None  # None = lockstep as fast as possible
    retransmit_s: float = 0.002
    link_timeout_s: float = 0.5
    startup_timeout_s: float = 10.0  # for the very first reply (the autopilot may be starting)
    # (``sitl-plant --startup-timeout``: STARTUP_TIMEOUT_S; inf waits for ever)
    sysid: int = 1
    out_dir: Path | None = None
    faults: LinkFaults | None = None
    spin: bool = True  # lockstep: busy-wait for the reply instead of sleeping in recv
    signing_key: bytes | None = None  # plant-link signing (per flight, from gcs sim)


class _PreviewSender:
    """The forward-looking sensor's scans as PREVIEW datagrams (seaskim.preview_wire)."""

    def __init__(self, plant: Plant, frame_us: int, opts: RunOptions) -> None:
        p = plant.config.preview
        assert p is not None
        self._plant, self._p, self._frame_us = plant, p, frame_us
        self._every = p.every_frames(plant.config.sensor_rate_hz)
        self._codec = PreviewCodec(opts.sysid, PLANT_COMPID, opts.signing_key)
        self._out = np.zeros(p.points)
        self.scans = self.missing = 0

    def at(self, frame: int) -> bytes | None:
        """The scan of ``frame`` (the plant at that frame), if one is due."""
        if frame % self._every:
            return None
        self.missing += self._plant.preview_scan(self._out)
        self.scans += 1
        p = self._p
        return self._codec.encode(frame * self._frame_us, frame // self._every,
                                  p.range_min_m, p.spacing_m, self._out)

    def summary(self) -> dict[str, object]:
        return {"sensor": asdict(self._p), "scans": self.scans,
                "samples_missing": self.missing}


def run(config: PlantConfig, opts: RunOptions, log: TextIO | None = None) -> int:
    """Fly until the duration, an impact, divergence, link loss, a stop signal or an output
    write failure; returns an exit code (docs/architecture.md, "Failure behaviour")."""
    log = sys.stderr if log is None else log  # at call time: stderr may have been replaced
    stop = STOP.install()  # a signal only sets the flag; the frame in progress completes
    steps = CompileSteps("sitl-plant", 2, log)  # a cold start compiles for tens of seconds
    with steps.step("the plant"):
        plant = Plant(config)
    for f in plant.faults:
        end = ("the end" if f.fault.duration_s == 0.0
               else f"{f.at_s + f.fault.duration_s:.2f} s")
        value = "" if f.fault.value is None else f" ({f.fault.value:g} {f.fault.kind_unit})"
        print(f"sitl-plant: fault {f.fault.kind}{value} from {f.at_s:.2f} s to {end}"
              + (" (random onset)" if f.fault.random_onset else ""), file=log, flush=True)
    if not stop:  # a signal during a compile: stop at the step's end, nothing written
        with steps.step("the flight core"):
            warm_up_frame(config)
    steps.finish()
    if stop:
        print(f"sitl-plant: stopped by {stop.signame} before the flight", file=log, flush=True)
        return ExitCode.INTERRUPTED
    frame_us = frame_period_us(config.sensor_rate_hz)
    # a fresh session id per process run tells the autopilot that a new simulation started
    link = PlantLockstep(frame_us, opts.sysid, PLANT_COMPID, opts.sysid,
                         session=secrets.randbelow(255) + 1,
                         signing=LinkSigning(opts.signing_key) if opts.signing_key else None)
    faults = opts.faults or LinkFaults()
    in_faults = LinkFaults(faults.loss, faults.dup, faults.reorder, faults.seed + 1)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind(opts.bind_addr)
    except OSError as e:
        sock.close()
        print(f"sitl-plant: error: cannot bind the plant link to {opts.bind_addr[0]}:"
              f"{opts.bind_addr[1]}: {e} (use --bind HOST:PORT)", file=log, flush=True)
        return EXIT_USAGE
    try:  # once, here: a name that does not resolve is a usage error, not a crash mid-flight
        autopilot_addr = (str(socket.getaddrinfo(opts.autopilot_addr[0], opts.autopilot_addr[1],
                                                 socket.AF_INET, socket.SOCK_DGRAM)[0][4][0]),
                          opts.autopilot_addr[1])
    except OSError as e:
        sock.close()
        print(f"sitl-plant: error: cannot resolve --autopilot {opts.autopilot_addr[0]}:"
              f"{opts.autopilot_addr[1]}: {e}", file=log, flush=True)
        return EXIT_USAGE
    # connected: the kernel drops every datagram that does not come from the autopilot;
    # what anyone sent between bind and connect is still queued: drop it (nothing genuine
    # can be, the autopilot only answers frames and none was sent yet)
    sock.connect(autopilot_addr)
    foreign = _drain(sock)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    out = opts.out_dir
    truth = tlog = None
    try:
        if out is not None:
            truth = RecordWriter(out / "plant_truth", TRUTH_COLUMNS, meta={
                "seed": config.seed, "hs_m": config.sea.hs_m, "fp_hz": config.sea.fp_hz,
                "encounter": config.encounter})
            tlog = TlogWriter(out / "flight.tlog")
    except RecordWriteError as e:
        print(f"sitl-plant: error: {e}", file=log, flush=True)
        if truth is not None:
            truth.close()
        sock.close()
        return EXIT_OUTPUT
    n_frames = int(round(opts.duration_s * config.sensor_rate_hz))
    outcome, code = "completed", EXIT_OK
    frame_wall_s = (1.0 / config.sensor_rate_hz / opts.speed) if opts.speed else 0.0
    clock = time.perf_counter  # one monotonic clock for pacing, timeouts and exchange times
    t_wall0 = clock()
    cpu0 = time.process_time()  # the loop's CPU time, for the summary (benchmarks)
    print(f"sitl-plant: plant link {sock.getsockname()[0]}:{sock.getsockname()[1]} -> "
          f"{opts.autopilot_addr[0]}:{opts.autopilot_addr[1]}, "
          + (f"paced x{opts.speed:g}" if opts.speed else "lockstep"), file=log, flush=True)
    last_reply_wall = clock()

    # One compiled call per frame (sitl_plant/_frame.py): reply bytes -> truth row in
    # ``rows`` and the next frame's sensor datagram in ``link.out``. The tlog entries of a
    # frame's replies (each with its receive time) are written after the next frame's
    # sensors are sent, while the autopilot computes (off the lockstep's critical path).
    core, ls, buf = plant.core, link.state, link.out
    # the fields the loop reads, as 1-element views of ls (by name, at an array's speed: a
    # field of a numpy record scalar takes ~0.3 us longer to read)
    datagram_len, split, rows_filled = ls["datagram_len"], ls["split"], ls["rows_filled"]
    key, sig, streams = link.key, link.sig, link.streams
    ls["last_frame"] = n_frames
    rows = (_frame.truth_rows(truth.row_block(ROW_BLOCK)) if truth is not None
            else _NO_ROWS)
    pending_replies: list[tuple[bytes, int]] = []

    def write_rows() -> None:  # the truth block's filled rows
        if truth is not None and rows_filled[0]:
            truth.write_block(int(rows_filled[0]))
        rows_filled[0] = 0

    def write_pending() -> None:
        if tlog is not None:
            for d, t_us in pending_replies:
                tlog.write_datagram(d, t_us)
        pending_replies.clear()

    faults_on = faults.active
    in_faults_on = in_faults.active
    sock_send = sock.send

    def send(d: bytes) -> None:
        for x in faults.process(d) if faults_on else (d,):
            try:
                sock_send(x)
            except ConnectionRefusedError:
                pass  # nobody on the autopilot's port (yet, or any more): link-loss rules

    def datagram_out() -> bytes:  # the frame in flight's datagram
        return buf[:datagram_len[0]].tobytes()

    frame_step = fast_entry(_frame.frame_step, core, b"", ls, key, sig, streams, rows, buf)
    preview = _PreviewSender(plant, frame_us, opts) if config.preview is not None else None


    k = 0
    fixed_ready = 0  # frames of the fixed-point wave precomputed (Plant.ensure_frames)
    current_timeout = -1.0
    spin = opts.spin and not opts.speed  # busy-wait for replies only in lockstep
    if spin:
        sock.setblocking(False)
    write_error: RecordWriteError | None = None
    exchange_s = 0.0
    exchange_hist = np.zeros(EXCHANGE_HIST_US + 1, np.int64)  # whole us; the last: longer
    retransmits = late_frames = 0
    limit = opts.startup_timeout_s  # the link timeout once the first reply is in
    rows_due = t_wall0 + ROWS_EVERY_S
    try:
        plant.ensure_frames(2 + _FIXED_AHEAD)
        fixed_ready = _FIXED_AHEAD
        _frame.frame_first(core, ls, 0, key, sig, buf)
        datagram = datagram_out()
        while True:
            if stop:
                raise _Stopped(stop.signame)
            t_send = clock()
            send(datagram)
            if t_send >= rows_due:  # a part-filled block too, as often as the file flushes
                write_rows()
                rows_due = t_send + ROWS_EVERY_S
            if tlog is not None:  # the last frame's replies, then this datagram
                if pending_replies:
                    write_pending()
                tlog.write_frames(datagram, int(split[0]))
            if preview is not None:  # its scan, just after the frame's sensors (issue 23):
                scan = preview.at(k)  # made while the autopilot steps the frame
                if scan is not None:
                    send(scan)
                    if tlog is not None:
                        tlog.write_datagram(scan, time.time_ns() // 1000)
            deadline = t_wall0 + (k + 1) * frame_wall_s if opts.speed else None
            status = _frame.FRAME_STALE
            sent_at = t_send
            while status < 0:
                if stop:
                    raise _Stopped(stop.signame)
                now = clock()
                if deadline is not None:
                    wait = min(deadline - now, opts.retransmit_s * 5)
                    if wait <= 0.0:
                        break
                else:
                    wait = opts.retransmit_s
                if now - last_reply_wall > limit:
                    raise _LinkLost(now - last_reply_wall)
                wait = max(wait, 1e-4)
                if spin:
                    pass
                elif wait != current_timeout:  # settimeout is a syscall: only when it changes
                    sock.settimeout(wait)
                    current_timeout = wait
                try:
                    data = _recv_spin(sock, wait) if spin else _recv(sock)
                except TimeoutError:
                    if deadline is None or clock() - sent_at >= opts.retransmit_s:
                        retransmits += 1
                        send(datagram)
                        if tlog is not None:
                            tlog.write_frames(datagram, -1)
                        sent_at = clock()
                    continue
                t_reply = clock()
                for d in in_faults.process(data) if in_faults_on else (data,):
                    if tlog is not None:
                        pending_replies.append((d, time.time_ns() // 1000))
                    if status >= 0:  # stepped already: a copy behind it is only counted
                        link.accept(d)
                        continue
                    status = frame_step(core, d, ls, key, sig, streams, rows, buf)
                    if status >= 0:
                        last_reply_wall = t_reply
                        exchange_s += t_reply - t_send
                        exchange_hist[min(int((t_reply - t_send) * 1e6), EXCHANGE_HIST_US)] += 1
                        limit = opts.link_timeout_s
            if status < 0:  # paced: no reply by the deadline, the actuators held
                late_frames += 1
                status = _frame.frame_finish(core, ls, key, sig, rows, buf)
            if status & _frame.ROWS_FULL:
                write_rows()
                status -= _frame.ROWS_FULL
            if status == _frame.FRAME_NEXT:
                k += 1
                datagram = datagram_out()
                if k >= fixed_ready:  # a window that slides: memory flat however long
                    plant.ensure_frames(k + 2 + _FIXED_AHEAD, from_frame=k)
                    fixed_ready = k + _FIXED_AHEAD
                if opts.speed:
                    pause = t_wall0 + k * frame_wall_s - clock()
                    if pause > 0:
                        time.sleep(pause)
                continue
            if status == _frame.FRAME_IMPACT:
                outcome, code = "impact", EXIT_IMPACT
                print(f"sitl-plant: IMPACT with the sea surface at t = {plant.t_s:.2f} s",
                      file=log, flush=True)
            elif status == _frame.FRAME_DIVERGED:
                outcome, code = "diverged", EXIT_DIVERGED
                print(f"sitl-plant: state diverged at t = {plant.t_s:.2f} s", file=log,
                      flush=True)
            elif status == _frame.FRAME_STALLED:
                outcome, code = Outcome.ENVELOPE, ExitCode.ENVELOPE
                print(f"sitl-plant: STALL: left the flight envelope at t = {plant.t_s:.2f} s",
                      file=log, flush=True)
            break
    except _LinkLost as e:
        outcome, code = "link_lost", EXIT_LINK_LOST
        print(f"sitl-plant: LINK LOST: no reply from the autopilot for {e.args[0]:.2f} s "
              f"(t = {plant.t_s:.2f} s)", file=log, flush=True)
    except _Stopped as e:
        outcome, code = "stopped", ExitCode.INTERRUPTED
        print(f"sitl-plant: stopped by {e.args[0]}", file=log, flush=True)
    except RecordWriteError as e:
        outcome, code, write_error = Outcome.OUTPUT_ERROR, EXIT_OUTPUT, e
    finally:
        wall = clock() - t_wall0
        cpu = time.process_time() - cpu0
        sock.close()
        stats = link.stats
        stats.retransmits, stats.late_frames = retransmits, late_frames
        stats.exchange_s_total = exchange_s
        for flush in (write_rows, write_pending):
            try:
                flush()
            except RecordWriteError as e:
                if write_error is None:
                    outcome, code, write_error = Outcome.OUTPUT_ERROR, EXIT_OUTPUT, e
        for w in (truth, tlog):
            if w is not None:
                try:
                    w.close()
                except RecordWriteError as e:
                    if write_error is None:
                        outcome, code, write_error = Outcome.OUTPUT_ERROR, EXIT_OUTPUT, e
    summary = {
        "outcome": outcome, "frames": k + 1, "sim_time_s": plant.t_s, "wall_time_s": wall,
        "rtf": plant.t_s / wall if wall > 0 else math.inf, "cpu_time_s": cpu,
        "retransmits": link.stats.retransmits, "stale_replies": link.stats.stale_replies,
        "late_frames": link.stats.late_frames,
        "exchange_us_mean": 1e6 * link.stats.exchange_s_total / max(link.stats.frames, 1),
        "exchange_us_quantiles": exchange_quantiles(exchange_hist),
        "dropped_datagrams": link.stats.counters.dropped, "foreign_source": foreign,
        "link_counters": asdict(link.stats.counters),
        "injected": {"out": asdict(faults.counters), "in": asdict(in_faults.counters)},
        **plant.honest_summary(),
        "faults": plant.faults_summary(),
        "preview": None if preview is None else preview.summary(),
    }
    if out is not None:
        try:
            write_text_atomic(out / "plant_summary.json", json.dumps(summary, indent=2))
        except OSError as e:
            if write_error is None:  # one message: the first file that failed
                outcome, code = Outcome.OUTPUT_ERROR, EXIT_OUTPUT
                write_error = RecordWriteError(out / "plant_summary.json", e)
    if write_error is not None:
        print(f"sitl-plant: error: {write_error} (exit {int(EXIT_OUTPUT)}; the records written so "
              "far stay readable)", file=log, flush=True)
    print(f"sitl-plant: {outcome}: {plant.t_s:.1f} s simulated in {wall:.2f} s wall "
          f"({summary['rtf']:.0f}x), {k + 1} frames, {link.stats.retransmits} retransmits, "
          f"{link.stats.counters.dropped} dropped datagrams", file=log, flush=True)
    return code


EXCHANGE_HIST_US = 10_000
"""The exchange times' histogram: whole microseconds up to this (longer ones in one bin)."""


def exchange_quantiles(hist: NDArray[np.int64]) -> dict[str, float | None]:
    """Median, 90th and 99th percentile (us, to the whole microsecond below) of the exchange
    times counted in ``hist`` (bin i: [i, i + 1) us; the last bin: that or longer)."""
    n = int(hist.sum())
    if n == 0:
        return {"p50": None, "p90": None, "p99": None}
    cum = np.cumsum(hist)
    return {f"p{q}": float(np.searchsorted(cum, q / 100 * n)) for q in (50, 90, 99)}


def warm_up_frame(config: PlantConfig) -> float:
    """Compile (or load from numba's cache) every compiled function of a frame before the
    lockstep starts, on a throwaway twin of the plant (its own random streams: the flight's
    are untouched) and the link's codec; returns the seconds it took."""
    t0 = time.perf_counter()
    twin = Plant(config)
    twin.measure()
    twin.set_actuators(twin.trim.thrust_n, twin.trim.elevator_rad)
    twin.truth()
    twin.advance()
    warm_up()
    # the compiled frame (sitl_plant/_frame.py) and the link's wrappers over it
    link = PlantLockstep(frame_period_us(config.sensor_rate_hz), 1, PLANT_COMPID, 1)
    rows, c = np.zeros(2, _frame.TRUTH_ROW), twin.core
    _frame.frame_first(c, link.state, 0, link.key, link.sig, link.out)
    reply = encode_actuators(actuator_wire(0, twin.trim.thrust_n, twin.trim.elevator_rad), 0,
                             1, 1)
    _frame.frame_step(c, reply, link.state, link.key, link.sig, link.streams, rows, link.out)
    _frame.frame_finish(c, link.state, link.key, link.sig, rows, link.out)
    link.offer(link.stamp_us // link.frame_us, twin.measurement)
    link.accept(reply)
    return time.perf_counter() - t0


SPIN_BUDGET_S = 300e-6
"""Longest busy-wait for a lockstep reply before sleeping: ~10x the idle exchange time."""


class _LinkLost(Exception):
    pass


class _Stopped(Exception):
    """Raised by the loop itself (never by a signal handler) between two steps."""


def _drain(sock: socket.socket) -> int:
    """Discard every datagram already queued on ``sock``; returns how many."""
    n = 0
    sock.setblocking(False)
    try:
        while True:
            sock.recv(65535)
            n += 1
    except (BlockingIOError, ConnectionRefusedError):
        pass
    finally:
        sock.setblocking(True)
    return n


def _recv(sock: socket.socket) -> bytes:
    """Blocking recv (with the socket's timeout); a refused port (ICMP) is a timeout."""
    try:
        return sock.recv(65535)
    except ConnectionRefusedError:
        raise TimeoutError from None


def _recv_spin(sock: socket.socket, timeout_s: float, spin_s: float = SPIN_BUDGET_S) -> bytes:
    """Busy-wait on a non-blocking socket for up to ``spin_s``, then sleep in select for the
    rest of ``timeout_s``. On an idle core the reply comes within the spin (a loopback round
    trip takes ~6 us this way against ~75 us when the process sleeps in recv:
    benchmarks/lockstep.py); when the cores are oversubscribed, sleeping hands the CPU to the
    autopilot, which is what the reply waits for."""
    now = time.monotonic()
    end = now + timeout_s
    spin_end = now + min(spin_s, timeout_s)
    recv = sock.recv
    while True:
        try:
            return recv(65535)
        except (BlockingIOError, ConnectionRefusedError):
            now = time.monotonic()
            if now >= spin_end:
                break
    if now < end:
        select.select((sock,), (), (), end - now)
        try:
            return recv(65535)
        except (BlockingIOError, ConnectionRefusedError):
            pass
    raise TimeoutError
