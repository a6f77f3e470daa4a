"""The recording path's memory (issue 12 item 13): ``gcs sim --rerun file`` sends a minute of
simulated time per batch (rerun's file sink keeps a footer entry per chunk until the file is
closed, so its memory grows with the batches, not the rows), and the Python side keeps nothing
per frame."""

from __future__ import annotations

import gc
import json
import math
import os
import subprocess
import sys
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np
import pytest

os.environ.setdefault("RERUN_ANALYTICS", "0")

import rerun as rr  # noqa: E402

from gcs_tools.flight import FlightSpec  # noqa: E402
from gcs_tools.review.logger import FlightLogger, new_recording  # noqa: E402
from gcs_tools.review.plots import PLOTS, Series  # noqa: E402
from gcs_tools.review.scene import View3D  # noqa: E402
from gcs_tools.review.simlive import FILE_BATCH_S, SimRerun  # noqa: E402

RATE_HZ = 100


def _series(t0_s: float, n: int) -> Series:
    """``n`` frames from ``t0_s`` with every signal the plots and the 3D view use."""
    t = t0_s + np.arange(n) / RATE_HZ
    keys = {k for p in PLOTS for k in p.needs} | {"x_m", "h_cal_m", "theta_rad",
                                                 "envelope_mask", "lyapunov"}
    s = {k: 0.1 * np.sin(t + i) for i, k in enumerate(sorted(keys))}
    s["lyapunov"] = s["lyapunov"] ** 2
    s["envelope_mask"] = np.zeros(n)
    s["x_m"] = 30.0 * t
    s["h_cal_m"] = 15.0 + s["h_cal_m"]
    s["t_s"] = t
    return s


class _Tail:
    """One second of frames per read, as the record tail gives them."""

    def __init__(self) -> None:
        self.t_s = 0.0
        self.more = False  # nothing left on disk after a read

    def read(self, final: bool = False, max_rows: int | None = None) -> Series:
        s = _series(self.t_s, RATE_HZ)
        self.t_s += 1.0
        return s


class _Rec:
    def __init__(self) -> None:
        self.flushes = 0

    def flush(self, timeout_sec: float = 0.0) -> None:
        self.flushes += 1


class _Backlog:
    """``seconds`` of frames already on disk (lockstep far ahead of the reader)."""

    def __init__(self, seconds: int) -> None:
        self.all = _series(0.0, seconds * RATE_HZ)
        self.at = 0
        self.sizes: list[int] = []

    @property
    def more(self) -> bool:
        return self.at < len(self.all["t_s"])

    def read(self, final: bool = False, max_rows: int | None = None) -> Series | None:
        n = len(self.all["t_s"]) - self.at if max_rows is None else max_rows
        s = {k: v[self.at:self.at + n] for k, v in self.all.items()}
        self.at += len(s["t_s"])
        self.sizes.append(len(s["t_s"]))
        return s if len(s["t_s"]) else None


class _Logger:
    def __init__(self) -> None:
        self.batches: list[Series] = []
        self.rec = _Rec()
        self.t_end_s = 0.0
        self.panels: set[str] = set()  # no optional review panel joins in flight

    def log_series(self, s: Series) -> None:
        self.batches.append(s)
        self.t_end_s = float(s["t_s"][-1])

    def log_events(self, *a: Any, **k: Any) -> None:
        pass

    def log_modes(self, *a: Any, **k: Any) -> None:
        pass


def _pumped(tmp_path: Path, kind: str, reads: int, **kw: Any) -> list[Series]:
    live = SimRerun(tmp_path, FlightSpec(), kind, **kw)
    live.tail = _Tail()  # type: ignore[assignment]
    log = _Logger()
    live.logger = log  # type: ignore[assignment]
    for _ in range(reads):
        live._pump(False)
    live._pump(True)
    return log.batches


def test_file_alone_sends_batch_s_of_simulated_time_per_batch(tmp_path: Path) -> None:
    """Given 2 FILE_BATCH_S + 30 reads of 1 s (wall time not a factor), when the file is the
    only sink, then the first read goes out at once, then two full batches of >= FILE_BATCH_S,
    and the final drain sends the rest; every frame is sent once, in order."""
    reads = int(2 * FILE_BATCH_S) + 30
    batches = _pumped(tmp_path, "file", reads, max_wait_s=math.inf)
    spans = [b["t_s"][-1] - b["t_s"][0] for b in batches]
    assert len(batches) == 4, spans
    assert len(batches[0]["t_s"]) == RATE_HZ
    assert all(s >= FILE_BATCH_S for s in spans[1:3]), spans
    t = np.concatenate([b["t_s"] for b in batches])
    np.testing.assert_array_equal(t, np.concatenate([_series(i, RATE_HZ)["t_s"]
                                                     for i in range(reads + 1)]))


def test_file_alone_reads_a_backlog_one_batch_at_a_time(tmp_path: Path) -> None:
    """Given 10 simulated minutes already on disk when the thread looks (lockstep ahead of
    it), when the file is the only sink, then no read holds more than one batch of rows, every
    batch is flushed before the next read, and every frame goes out once, in order."""
    live = SimRerun(tmp_path, FlightSpec(), "file", max_wait_s=math.inf)
    live.tail = _Backlog(600)  # type: ignore[assignment]
    log = _Logger()
    live.logger = log  # type: ignore[assignment]
    live._pump(False)
    live._pump(True)  # the flight's end: the last, shorter batch
    batch_rows = FILE_BATCH_S * RATE_HZ + 1
    assert max(live.tail.sizes) <= batch_rows, live.tail.sizes  # type: ignore[attr-defined]
    assert max(len(b["t_s"]) for b in log.batches) <= batch_rows
    assert len(log.batches) >= 600 / FILE_BATCH_S
    assert log.rec.flushes == len(log.batches)
    np.testing.assert_array_equal(np.concatenate([b["t_s"] for b in log.batches]),
                                  _series(0.0, 600 * RATE_HZ)["t_s"])


@pytest.mark.parametrize("kind", ["connect", "serve"])
def test_a_viewer_gets_every_read_at_once(tmp_path: Path, kind: str) -> None:
    """Given a live viewer, each read goes out as its own batch (it is watched as it flies)."""
    batches = _pumped(tmp_path, kind, 5)
    assert [len(b["t_s"]) for b in batches] == [RATE_HZ] * 6


def test_the_wall_clock_cap_sends_a_short_batch(tmp_path: Path) -> None:
    """Given max_wait_s = 0 (the oldest rows have waited long enough at once), the file gets
    every read, however little simulated time it holds."""
    batches = _pumped(tmp_path, "file", 5, max_wait_s=0.0)
    assert [len(b["t_s"]) for b in batches] == [RATE_HZ] * 6


def recording_growth(out: Path) -> tuple[list[int], int]:
    """The traced heap growth from our code over batches 40-70 and 70-100 of 100 one-second
    batches logged to a file sink, and the rows logged (run in a fresh interpreter by the
    test below: another test's thread still running gcs_tools code would count too)."""
    rec = new_recording("memory-test")
    rec.set_sinks(rr.FileSink(str(out / "m.rrd")))
    log = FlightLogger(rec, waves=None, view=View3D())
    log.begin({})
    ours = [tracemalloc.Filter(True, "*/gcs_tools/*", all_frames=True)]

    def snapshot() -> tracemalloc.Snapshot:
        rec.flush(timeout_sec=20.0)  # what rerun still holds of the last batches
        gc.collect()
        return tracemalloc.take_snapshot().filter_traces(ours)

    tracemalloc.start(8)
    try:
        shots = []
        for i in range(100):
            if i in (40, 70):  # two windows of 30 batches (3,000 frames) each
                shots.append(snapshot())
            log.log_series(_series(float(i), RATE_HZ))
        shots.append(snapshot())
    finally:
        tracemalloc.stop()
        rec.flush(timeout_sec=20.0)
        rec.disconnect()
    return [sum(d.size_diff for d in b.compare_to(a, "filename"))
            for a, b in zip(shots, shots[1:])], log.rows  # noqa: B905


def test_recording_path_keeps_no_per_frame_python_objects(tmp_path: Path) -> None:
    """Given 100 one-second batches (10,000 frames, the 3D pose and trail included) logged to a
    file sink, the traced Python heap allocated from our code (any frame in gcs_tools)
    over batches 40-70 or 70-100 (each after a flush; before that rerun's own buffers still
    grow: ~20 kB with the lift and estimator panels) grows by less than 4 bytes a frame,
    i.e. 400 bytes a batch (the trail is bounded to its 30 s; a float kept per frame would be
    24 bytes each, a batch's series ~18 kB). Measured in a fresh interpreter."""
    code = ("import json, sys; from pathlib import Path; "
            "from tests.test_review_memory import recording_growth; "
            "print(json.dumps(recording_growth(Path(sys.argv[1]))))")
    r = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True,
                       text=True, timeout=120, cwd=Path(__file__).resolve().parents[1],
                       env={**os.environ, "RERUN_ANALYTICS": "0"})
    assert r.returncode == 0, r.stderr
    grown, rows = json.loads(r.stdout.strip().splitlines()[-1])
    # a leak grows in both windows; a one-time allocation (a lazy import or a buffer that
    # rerun sizes once, seen on a fresh clone's first run) lands in one of them. Noise seen:
    # up to 7.2 kB a window (rerun's send path, reached through our frames); a float array
    # kept per batch is ~0.9 kB a batch, 27 kB a window, a float per frame 72 kB
    assert min(abs(g) for g in grown) < 4 * 30 * RATE_HZ, grown
    assert rows == 100 * RATE_HZ
