"""Waits of the process tests on simulated time (bounded wall time, never a bare sleep)."""

from __future__ import annotations

import time
from pathlib import Path

from sitl_plant.process import TRUTH_COLUMNS


def wait_sim_time(out: Path, t_s: float, rate_hz: float = 100.0, timeout_s: float = 40.0) -> None:
    """Until the plant's truth record on disk in ``out`` reaches ``t_s`` of simulated time."""
    row = 8 * len(TRUTH_COLUMNS)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        p = out / "plant_truth.f64"
        if p.exists() and p.stat().st_size // row >= t_s * rate_hz:
            return
        time.sleep(0.05)
    raise AssertionError(f"the flight did not reach {t_s} s of simulated time "
                         f"within {timeout_s:g} s")


def wait_growth(path: Path, size: int, timeout_s: float = 20.0) -> None:
    """Until ``path`` is larger than ``size`` bytes (something more was written)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and path.stat().st_size > size:
            return
        time.sleep(0.05)
    raise AssertionError(f"{path} did not grow past {size} bytes within {timeout_s:g} s")


def wait_settled(path: Path, quiet_s: float = 0.5, timeout_s: float = 20.0) -> None:
    """Until ``path`` has not changed size for ``quiet_s`` (a batch finished writing)."""
    deadline = time.monotonic() + timeout_s
    size, since = -1, time.monotonic()
    while time.monotonic() < deadline:
        now_size = path.stat().st_size if path.exists() else -1
        if now_size != size:
            size, since = now_size, time.monotonic()
        elif time.monotonic() - since >= quiet_s:
            return
        time.sleep(0.02)
    raise AssertionError(f"{path} kept changing for {timeout_s:g} s")
