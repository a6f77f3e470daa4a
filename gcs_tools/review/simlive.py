"""The rerun side of a running ``gcs sim`` flight (:class:`SimRerun`), fed from a thread of the
gcs process that tails the record files."""

from __future__ import annotations

import math
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from autopilot.laws import LAWS
from gcs_tools.flight import FlightSpec
from gcs_tools.review.blueprint import review_blueprint
from gcs_tools.review.logger import (
    FlightLogger,
    finish_flight,
    log_progress,
    new_recording,
    run_properties,
)
from gcs_tools.review.nice import lower_priority
from gcs_tools.review.plots import Series
from gcs_tools.review.scene import DEFAULT_VIEW, View3D, flight_waves
from gcs_tools.review.server import start_server, stop_server
from gcs_tools.review.simfiles import SimRecordTail, sim_outcome

STUCK_RECORDINGS: list[object] = []
"""Recordings whose writer failed (a full disk): never flushed or dropped again (see
:meth:`SimRerun.finish`); ``gcs`` exits without finalising them."""
FINAL_FLUSH_TIMEOUT_S = 20.0
"""The longest the last flush of a flight's recording may take before it is given up."""

FILE_BATCH_S = 120.0
"""``file`` only: simulated seconds per batch (unless :data:`FILE_MAX_WAIT_S` passes first)."""

FILE_MAX_WAIT_S = 15.0
"""``file`` only: the longest (wall s) rows wait in the gcs before they go to the file (the
file's latency for a reader in flight or after a kill -9; the records on disk have it all)."""

FLUSH_TIMEOUT_S = 20.0
"""``file`` only: the longest a batch may take to reach the file before the logging gives up
(a full disk: rerun's writer has died)."""


def _concat(parts: list[Series]) -> Series:
    if len(parts) == 1:
        return parts[0]
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def spec_panels(spec: FlightSpec) -> set[str]:
    """The optional review panels a flight starts with: the lift loop for a law with a pitch
    demand (the attitude laws), the estimator in mode mean or clearance."""
    panels = set()
    if "theta_c_rad" in LAWS[spec.controller].debug_fields:
        panels.add("Lift loop")
    if dict(spec.params).get("HGT_MODE", 0.0):
        panels.add("Sea estimator")
    return panels


class SimRerun:
    """The rerun side of one ``gcs sim`` flight, run from a thread of the gcs process.

    It tails the flight's record files every ``period_s`` of wall time (the lockstep processes
    never wait for it) and sends the rows to ``OUT/flight.rrd`` (``file``), and also to a viewer
    (``connect`` URL, or ``serve``: a ``rerun --serve-web`` on 127.0.0.1 it starts).

    The first rows read go out at once; then a batch goes out once ``batch_s`` simulated
    seconds are waiting or the oldest rows have waited ``max_wait_s`` of wall time. With a
    viewer: every ``period_s`` (it is watched live). ``file`` alone: :data:`FILE_BATCH_S` /
    :data:`FILE_MAX_WAIT_S`, because rerun's file sink keeps a footer entry per chunk (~27
    chunks a batch, ~3.7 kB each with the run properties) in memory until the file is closed:
    the gcs's memory grows with the number of batches, not with the rows (docs/benchmarks.md,
    "gcs sim: memory with rerun on").

    ``file`` alone, the rows are read at most one batch at a time, however far ahead the
    flight is (lockstep flies at 100-300x), and each batch is flushed to the file before the
    next is read: what the gcs holds of the recording in flight is one batch, not what a
    second (or a starved, niced thread's minute) of lockstep wrote.

    The file grows as the flight goes (a killed gcs leaves what was sent, readable with
    ``RrdReader(...).stream()``); :meth:`finish` drains the rest, adds the events, modes and
    outcome, and closes it with its footer. ``gcs review OUT`` rebuilds it from the records.
    """

    def __init__(self, out: Path, spec: FlightSpec, kind: str = "file", url: str = "",
                 web_port: int = 9090, grpc_port: int = 9876, view: View3D | None = DEFAULT_VIEW,
                 period_s: float = 1.0, batch_s: float | None = None,
                 max_wait_s: float | None = None) -> None:
        self.out, self.spec, self.kind = out, spec, kind
        self.url, self.web_port, self.grpc_port = url, web_port, grpc_port
        self.view, self.period_s = view, period_s
        live = kind in ("connect", "serve")
        self.batch_s = (0.0 if live else FILE_BATCH_S) if batch_s is None else batch_s
        self.max_wait_s = (period_s if live else FILE_MAX_WAIT_S) if max_wait_s is None \
            else max_wait_s
        # file alone: reads of one batch at most (rows), each batch flushed before the next
        self.bounded = not live
        self.max_rows = (int(math.ceil(self.batch_s * spec.sensor_rate_hz)) + 1
                         if self.bounded and math.isfinite(self.batch_s) and self.batch_s > 0
                         else None)
        self._flush_failed = False
        self._waiting: list[Series] = []  # rows read, not sent yet
        self._waiting_since = 0.0  # monotonic s of the oldest
        self.rrd = out / "flight.rrd"
        self.tail = SimRecordTail(out)
        self.logger: FlightLogger | None = None
        self._panels: set[str] = set()  # the optional panels of the layout sent
        self.server: subprocess.Popen[bytes] | None = None
        self.batches = 0
        self.error: BaseException | None = None
        self._stop = threading.Event()
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="rerun-sim", daemon=True)

    def start(self) -> None:
        """Start the thread (it builds the recording, then sends a batch every period)."""
        self._thread.start()

    def _setup(self) -> FlightLogger:
        if self.kind == "serve":
            self.server = start_server(self.web_port, self.grpc_port)
            self.url = f"rerun+http://127.0.0.1:{self.grpc_port}/proxy"
            print(f"gcs sim: rerun web viewer on http://127.0.0.1:{self.web_port}/?url="
                  f"rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{self.grpc_port}%2Fproxy",
                  file=sys.stderr, flush=True)
        rec = new_recording(self.spec.key())
        sinks: list[Any] = [rr.FileSink(str(self.rrd))]
        if self.kind in ("connect", "serve"):
            sinks.insert(0, rr.GrpcSink(self.url))
        rec.set_sinks(*sinks)
        self._panels = spec_panels(self.spec)
        self._send_blueprint(rec)
        rec.send_recording_name(f"gcs sim {self.spec.key()}")
        waves = flight_waves(self.spec) if self.view is not None else None
        cfg = self.spec.plant_config()
        log = FlightLogger(rec, waves=waves, view=self.view, envelope=cfg.envelope,
                           thrust_max_n=cfg.plant_airframe_nominal.thrust_max_n)
        log.begin(run_properties(self.spec, f"gcs sim ({self.kind})", None))
        return log

    def _send_blueprint(self, rec: rr.RecordingStream) -> None:
        rec.send_blueprint(review_blueprint([""], with_3d=self.view is not None,
                                            duration_s=self.spec.scenario.duration_s,
                                            optional=sorted(self._panels)))

    def _pump(self, final: bool) -> None:
        """Read what the flight has written (a batch at most per read, file alone) and send
        each batch that is due."""
        while True:
            s = self.tail.read(final, None if self.max_rows is None else max(
                self.max_rows - sum(len(w["t_s"]) for w in self._waiting), 1))
            self._queue(s)
            more = self.tail.more
            self._send_due(final and not more)
            if not more or s is None:
                break
        if final and self.tail.more:  # records a bounded read cannot finish: all at once
            self._queue(self.tail.read(True))
            self._send_due(True)

    def _queue(self, s: Series | None) -> None:
        if s is not None and len(s["t_s"]):
            if not self._waiting:
                self._waiting_since = time.monotonic()
            self._waiting.append(s)

    def _send_due(self, final: bool) -> None:
        if not self._waiting or self.logger is None:
            return
        span_s = float(self._waiting[-1]["t_s"][-1] - self._waiting[0]["t_s"][0])
        # the first rows go out at once: the file shows the flight has started (its first
        # events and mode) within a second or two, as a viewer does
        # (a full read's worth of rows counts as a batch: its span may round below batch_s)
        full = self.max_rows is not None \
            and sum(len(w["t_s"]) for w in self._waiting) >= self.max_rows
        if final or self.batches == 0 or span_s >= self.batch_s or full \
                or time.monotonic() - self._waiting_since >= self.max_wait_s:
            batch, self._waiting = _concat(self._waiting), []
            self.logger.log_series(batch)
            del batch
            if not self.logger.panels <= self._panels:
                # a law or mode changed in flight: its panel joins the layout
                self._panels |= self.logger.panels
                self._send_blueprint(self.logger.rec)
            log_progress(self.logger, self.spec)
            self.batches += 1
            if self.bounded:
                # the batch on disk before the next is read: rerun's queues hold one batch
                try:
                    self.logger.rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
                except Exception:
                    self._flush_failed = True
                    raise

    def _loop(self) -> None:
        lower_priority()
        try:
            self.logger = self._setup()
        except BaseException as e:  # the flight goes on; reported at the end
            self.error = e
            self._ready.set()
            return
        self._ready.set()
        try:
            while not self._stop.wait(self.period_s):
                self._pump(False)
        except BaseException as e:
            self.error = e

    def finish(self) -> None:
        """Drain what is left, then events, modes and the outcome; close the file."""
        self._stop.set()
        self._ready.wait()
        self._thread.join()
        if self.logger is None:
            return
        if self._flush_failed:  # rerun's writer is gone (a full disk): as below
            self._give_up()
            return
        try:
            if self.error is None:
                self._pump(True)
            outcome, summary = sim_outcome(self.out)
            finish_flight(self.logger, self.spec, outcome, summary)
            # bounded: with the disk full under flight.rrd, rerun's writer dies and an unbounded
            # flush waits for ever (seen on a 4 MiB tmpfs); a timeout raises instead
            self.logger.rec.flush(timeout_sec=FINAL_FLUSH_TIMEOUT_S)
            self.logger.rec.disconnect()
        except Exception as e:  # e.g. the disk filled under flight.rrd: reported, not raised
            self.error = self.error or e
            # and rerun (0.41) then blocks in every later flush or drop of this recording
            # (its exit hook, disconnect, the stream's __del__): seen on a 4 MiB tmpfs, gcs
            # never exited. The recording is kept alive, its hook removed, and the process
            # ends without finalising it (gcs_tools.__main__, STUCK_RECORDINGS).
            self._give_up()

    def _give_up(self) -> None:
        """Keep the recording alive, unhooked: rerun would block on it for ever."""
        import rerun

        assert self.logger is not None
        rerun.unregister_shutdown()
        STUCK_RECORDINGS.append(self.logger.rec)

    def stop_server(self) -> None:
        if self.server is not None:
            stop_server(self.server)
            self.server = None
