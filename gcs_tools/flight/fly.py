"""One flight in-process: the plant and the autopilot's controller joined through the wire
contract's rounding (no sockets), the whole flight in compiled code
(:func:`gcs_tools.flight.loop.fly_frames`).

The same plant, controller and rounding code run in the two-process SITL, so a flight here
and through ``gcs sim`` with the same seed give the same trajectory.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from autopilot.control import Controller
from autopilot.failsafes import rejected_summary
from autopilot.laws._failsafe import FS_RADAR
from autopilot.vehicle import LAW_FIELDS, failsafe_changes, failsafe_summary
from gcs_tools.flight.loop import N_NAMED, ROW, STATUS_OUTCOMES, fly_frames, preview_run
from gcs_tools.flight.metrics import flight_metrics
from gcs_tools.flight.records import SIGNALS
from gcs_tools.flight.spec import FlightSpec
from seaskim import wire
from seaskim.outcomes import Outcome
from sitl_plant.plant import Plant


@dataclass
class FlightResult:
    spec: FlightSpec
    series: dict[str, NDArray[np.float64]]
    outcome: Outcome  # COMPLETED, IMPACT, DIVERGED or ENVELOPE
    wall_time_s: float
    steps: int
    faults: list[dict[str, Any]] = field(default_factory=list)
    """The injected faults and the frames each was active (``Plant.faults_summary``)."""

    def metrics(self, skip_s: float = 0.0) -> dict[str, Any]:
        """Table 5-7 metrics over the flight (or after ``skip_s``) and the sea metrics."""
        spec = self.spec
        return flight_metrics(self.series, self.outcome, skip_s,
                              airframe=spec.plant_config().plant_airframe_nominal,
                              hold_from_s=spec.scenario.descent_end_s,
                              h_min_m=spec.param_set()["H_MIN"]) | {
            "wall_time_s": self.wall_time_s, "steps": self.steps} | failsafe_summary(
            failsafe_changes(self.series["t_s"], self.series["failsafe"])) | rejected_summary(
            *rejected_frames(self.series)) | command_error(
            self.series, spec.scenario.descent_end_s, spec.param_set())

    def summary(self) -> dict[str, Any]:
        """What ``gcs fly --json`` writes: :meth:`metrics`, the airspeed's range in the hold
        (``v_min_m_s``, ``v_max_m_s``), the flight's ``key`` and its ``faults``."""
        v_hold = self.series["v_m_s"][self.series["t_s"] >= self.spec.scenario.descent_end_s]
        v_range = ({"v_min_m_s": float(v_hold.min()), "v_max_m_s": float(v_hold.max())}
                   if len(v_hold) else {})
        return self.metrics() | v_range | {"key": self.spec.key(), "faults": self.faults}


def rejected_frames(series: dict[str, NDArray[np.float64]]) -> tuple[int, float]:
    """The returns judged unhealthy (a return, ``radar_valid``, not used, ``radar_healthy``
    0) and the first one's time (NaN: none)."""
    rejected = np.flatnonzero((series["radar_valid"] == 1.0) & (series["radar_healthy"] == 0.0))
    return len(rejected), float(series["t_s"][rejected[0]]) if len(rejected) else math.nan


COMMAND_GAP_M = 10.0
"""``cmd_error_over_10m_s``: the time the aircraft is more than this from its command."""


def command_error(series: dict[str, NDArray[np.float64]], hold_from_s: float,
                  params: Mapping[str, float]) -> dict[str, float]:
    """How far the aircraft is from the height it was commanded after the descent (issue
    24's "no flight more than 10 m from its commanded height for long"): in follow mode the
    true height above the local surface against the reference; in modes mean and clearance
    the true INS height above the mean surface (MSL) against it; in the radar failsafe the
    true INS height against the failsafe's climb (``_failsafe.failsafe_reference`` again,
    from its entry's INS height above the mean surface as estimated then, at FS_CLIMB_RATE
    to FS_CLIMB_HGT, or the reference where higher). ``cmd_error_max_m`` and
    ``cmd_error_over_10m_s`` (the time beyond :data:`COMMAND_GAP_M`); NaN: no frame after
    the descent."""
    t = series["t_s"]
    hold = t >= hold_from_s
    if not hold.any():
        return {"cmd_error_max_m": math.nan, "cmd_error_over_10m_s": math.nan}
    fs = (np.nan_to_num(series["failsafe"]).astype(np.int64) & FS_RADAR) != 0
    h_cmd = series["h_d_m"].copy()
    if fs.any():
        k0 = int(np.argmax(fs))
        mean0 = series["eta_mean_m"][k0]
        h0 = series["h_cal_m"][k0] - (mean0 if math.isfinite(mean0) else 0.0)
        climb, rate = params["FS_CLIMB_HGT"], params["FS_CLIMB_RATE"]
        ramp = h0 + rate * (t - t[k0]) if h0 < climb else np.full(len(t), h0)
        fs_cmd = np.minimum(ramp, climb) if h0 < climb else ramp
        h_cmd = np.where(fs, np.maximum(fs_cmd, h_cmd), h_cmd)
    on_mean = (series["height_mode"] != 0) | fs
    flown = np.where(on_mean, series["h_cal_m"], series["h_m"])
    err = np.abs(flown - h_cmd)[hold]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return {"cmd_error_max_m": float(np.nanmax(err)),
            "cmd_error_over_10m_s": float(np.count_nonzero(err > COMMAND_GAP_M) * dt)}


def fly(spec: FlightSpec, record_every: int = 1) -> FlightResult:
    """Fly ``spec`` in-process (the whole flight in compiled code, ``loop.fly_frames``);
    records every ``record_every``-th frame."""
    if record_every < 1:
        raise ValueError(f"record_every must be >= 1, got {record_every}")
    t_wall = time.perf_counter()
    plant = Plant(spec.plant_config())
    ctrl = Controller(spec.param_set())
    cfg = plant.config
    frame_us = wire.frame_period_us(cfg.sensor_rate_hz)
    dt = frame_us * 1e-6  # the autopilot process uses the same control period
    n_frames = int(round(spec.scenario.duration_s * cfg.sensor_rate_hz))
    plant.ensure_frames(n_frames + 1)
    ctl = ctrl.core()
    table, h0 = spec.scenario.reference().table()
    rec = np.empty(n_frames // record_every + 1, ROW)
    law_cols = np.array([LAW_FIELDS.index(f) for f in ctrl.debug_fields if f in LAW_FIELDS],
                        dtype=np.int64)
    pv = preview_run(cfg.preview, cfg.sensor_rate_hz, plant.preview_rng, ctl)
    steps, status, n_rec = fly_frames(plant.core, ctl, table, h0, n_frames, frame_us, dt,
                                      record_every, law_cols, rec, pv)
    series = {name: rec[name][:n_rec].copy() for name in SIGNALS[:N_NAMED]} | {
        name: rec["law"][:n_rec, i].copy() for i, name in enumerate(LAW_FIELDS)}
    return FlightResult(spec, series, Outcome(STATUS_OUTCOMES[status]),
                        time.perf_counter() - t_wall, steps, plant.faults_summary())
