"""Telemetry review in rerun: a flight's series, events, modes and a 3D view, logged to a
``rr.RecordingStream`` the caller owns (never the global one).

Layers, top to bottom:

- computation (no rerun, no files): :func:`plot_columns` (the plotted groups, degrees at the
  edge), :func:`sim_time_ns`, :func:`surface_eta_m` / :func:`surface_vertices` (the wave sheet
  from the plant's :class:`~sitl_plant.waves.WaveField`), :func:`aircraft_quaternions`,
  :func:`flight_events`, :func:`mode_changes`, :func:`tlog_columns` (MAVLink messages to
  columns);
- logging: :class:`FlightLogger` takes series batches (``gcs_tools.flight.SIGNALS`` names) in
  time order and sends them with ``send_columns``; :func:`log_flight` is one whole flight;
- I/O: :func:`write_sim_rrd` (a ``gcs sim`` folder's records to ``flight.rrd``),
  :class:`LiveSim` (tails the record files of a running ``gcs sim`` from the gcs process and
  sends ~1 s batches, so the lockstep loop never waits for the logger),
  :func:`tlog_to_rrd`, :func:`compare_rrd`, :func:`serve_rrd`.
"""

from __future__ import annotations

import importlib.metadata
import json
import math
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
from numpy.typing import NDArray

from autopilot.reference import PaperScenario
from gcs_tools.blueprint import review_blueprint
from gcs_tools.flight import BAND_FRACTION, FlightResult, FlightSpec
from seaskim.airframe import AirframeParams
from seaskim.records import RecordTail
from seaskim.wire import ELEVATOR_FULL_SCALE_RAD, THRUST_FULL_SCALE_N
from sitl_plant.waves import WaveField, sea_state, synthesize

Series = dict[str, NDArray[np.float64]]
Event = tuple[float, str, str]
"""(sim time s, level, text); level is a ``rr.TextLogLevel`` name: TRACE DEBUG INFO WARN
ERROR CRITICAL. Later producers (GCS commands, ACKs, parameter changes) append to the list."""

APP_ID = "seaskim"
SIM_TIME = "sim_time"
LOG_TIME = "log_time"
VEHICLE_TIME = "vehicle_time"

_AIRFRAME = AirframeParams()
THRUST_MAX_N = _AIRFRAME.thrust_max_n
ELEVATOR_MAX_DEG = round(math.degrees(_AIRFRAME.elevator_max_rad), 9)  # 30, not 29.999999999999996


# ---- computation: what is plotted -----------------------------------------------------------

@dataclass(frozen=True)
class Plot:
    """One plotted entity: several series sharing a time axis and a unit."""

    entity: str
    names: tuple[str, ...]
    colors: tuple[tuple[int, int, int], ...]
    needs: tuple[str, ...]
    widths: tuple[float, ...] | None = None
    """Line widths (default 1.6 each; references and limits thinner)."""


PLOTS: tuple[Plot, ...] = (
    Plot("height/tracking_m", ("h_d_m - 3 %", "h_d_m + 3 %", "h_d_m", "h_m"),
         ((120, 120, 120), (120, 120, 120), (255, 255, 255), (66, 165, 245)),
         ("h_m", "h_d_m"), (1.0, 1.0, 1.2, 2.0)),
    Plot("height/sea_m", ("eta_m (sea at the aircraft)", "h_cal_m (altitude above MSL)"),
         ((38, 198, 218), (255, 167, 38)), ("eta_m", "h_cal_m")),
    Plot("disturbance/d_m_s2", ("d_m_s2 (true, -eta_ddot)", "d_hat_m_s2 (NDO)"),
         ((239, 83, 80), (102, 187, 106)), ("d_m_s2", "d_hat_m_s2")),
    Plot("disturbance/ndo_gain", ("L(X) ndo_gain",), ((171, 71, 188),), ("ndo_gain",)),
    Plot("controls/thrust_n", ("thrust_n",), ((255, 202, 40),), ("thrust_n",)),
    Plot("controls/elevator_deg", ("elevator_deg",), ((126, 87, 194),), ("elevator_rad",)),
    Plot("attitude/pitch_deg", ("theta_deg", "theta_d_deg (reference)"),
         ((66, 165, 245), (255, 255, 255)), ("theta_rad", "theta_d_rad")),
    Plot("attitude/q_deg_s", ("q_deg_s",), ((38, 166, 154),), ("q_rad_s",)),
    Plot("attitude/flight_path_deg", ("alpha_deg", "gamma_deg"),
         ((255, 112, 67), (156, 204, 101)), ("alpha_rad", "gamma_rad")),
    Plot("speed/v_m_s", ("v_m_s",), ((236, 64, 122),), ("v_m_s",)),
    Plot("stability/sqrt_lyapunov", ("sqrt(V) (Eq. 22)",), ((255, 238, 88),), ("lyapunov",)),
    Plot("stability/errors", ("e_h_m", "e_2u_m_s"), ((66, 165, 245), (239, 83, 80)),
         ("e_h_m", "e_2u_m_s")),
)
"""The review's time-series entities (relative to a run prefix) and what they need."""

LIMITS: tuple[tuple[Plot, tuple[float, ...]], ...] = (
    (Plot("controls/thrust_limits_n", ("thrust_max_n (800 N)", "thrust_min_n (0 N)"),
          ((229, 57, 53), (229, 57, 53)), ("thrust_n",), (1.0, 1.0)),
     (THRUST_MAX_N, _AIRFRAME.thrust_min_n)),
    (Plot("controls/elevator_limits_deg", ("elevator_max_deg (+30)", "elevator_min_deg (-30)"),
          ((229, 57, 53), (229, 57, 53)), ("elevator_rad",), (1.0, 1.0)),
     (ELEVATOR_MAX_DEG, -ELEVATOR_MAX_DEG)),
)
"""Actuator limits (Table 2), drawn as constant lines: two rows per batch, not one per frame."""


def plot_columns(series: Series) -> list[tuple[Plot, NDArray[np.float64]]]:
    """Each plot whose signals ``series`` has, with its (n, k) values (degrees at this edge)."""
    out: list[tuple[Plot, NDArray[np.float64]]] = []
    for p in PLOTS:
        if not all(k in series for k in p.needs):
            continue
        s = series
        if p.entity == "height/tracking_m":
            cols = [s["h_d_m"] * (1.0 - BAND_FRACTION), s["h_d_m"] * (1.0 + BAND_FRACTION),
                    s["h_d_m"], s["h_m"]]  # h last: drawn on top
        elif p.entity == "stability/sqrt_lyapunov":
            with np.errstate(invalid="ignore"):
                cols = [np.sqrt(s["lyapunov"])]
        else:
            cols = [np.degrees(s[k]) if k.endswith(("_rad", "_rad_s")) else s[k]
                    for k in p.needs]
        out.append((p, np.column_stack(cols)))
    return out


def sim_time_ns(t_s: NDArray[np.float64]) -> NDArray[np.timedelta64]:
    """Frame times (s) as exact integer nanoseconds for the ``sim_time`` timeline."""
    return np.rint(np.asarray(t_s, dtype=float) * 1e9).astype(np.int64).astype("timedelta64[ns]")


# ---- computation: the 3D view ---------------------------------------------------------------

@dataclass(frozen=True)
class View3D:
    """The 3D view: the wave sheet around the aircraft, the aircraft's pose and its trail.

    Coordinates: x along track (m), y to the left, z up; every vertical coordinate (sea and
    aircraft) is multiplied by ``vertical_exaggeration``.
    """

    surface_rate_hz: float = 4.0
    vertical_exaggeration: float = 1.0
    ahead_m: float = 300.0
    behind_m: float = 150.0
    half_width_m: float = 60.0
    n_along: int = 61
    pose_rate_hz: float = 25.0
    trail_s: float = 30.0
    trail_rate_hz: float = 2.0
    aircraft_scale: float = 4.0
    """The aircraft box is drawn this many times its size (3 m is a dot over 450 m of sea)."""
    follow_aircraft: bool = True
    """x measured from the aircraft (it stays at x = 0, the sea and the trail move under it:
    a fixed camera always sees it); False: from the start of the flight."""


def flight_waves(spec: FlightSpec) -> WaveField:
    """The sea the plant synthesises for ``spec`` (its seed split as in ``Plant.__init__``).

    Not ``flight_waves(spec)``: building a PlantConfig solves the trim, which
    imports scipy.optimize (~0.7 s of CPU beside a running flight). tests/test_review.py
    checks that both give the same arrays."""
    wave_seed = np.random.SeedSequence(spec.seed).spawn(2)[0]
    return synthesize(sea_state(spec.sea_level, spec.preset), np.random.default_rng(wave_seed),
                      spec.n_wave_components, spec.encounter)


def surface_eta_m(waves: WaveField, t_s: NDArray[np.float64], x_m: NDArray[np.float64],
                  xi_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Sea surface (m), shape (len(t_s), len(xi_m)): at along-track offsets ``xi_m`` from the
    aircraft at x = ``x_m[j]`` and time ``t_s[j]``.

    Head/following seas: the plant's eta(t, x) = sum a cos(omega t + kappa k x + phase) at
    x = x_m + xi (:meth:`WaveField.at`). A fixed encounter (the paper's: the aircraft sees the
    sea of one point) has no spatial picture; it is drawn as the head sea around that point,
    so the sheet moves with the aircraft and equals the plant's eta under it. The same sum as
    the plant's, factored as Re[(a e^{i(omega t + kappa k x0 + phase)}) . e^{i kappa k xi}] so
    that a batch of sheets costs one complex matrix product (tests/test_review.py checks it
    against :meth:`WaveField.at` and the recorded eta).
    """
    kappa = waves.kappa if waves.kappa != 0.0 else 1.0
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    x0 = np.atleast_1d(np.asarray(x_m, dtype=float)) if waves.kappa != 0.0 else np.zeros(len(t))
    k = waves.wavenumber_rad_m
    z = waves.amplitude_m * np.exp(1j * (np.outer(t, waves.omega_rad_s) + kappa * np.outer(x0, k)
                                         + waves.phase_rad))
    e = np.exp(1j * kappa * np.outer(np.asarray(xi_m, dtype=float), k))
    return (z @ e.T).real


def surface_offsets_m(view: View3D) -> NDArray[np.float64]:
    return np.linspace(-view.behind_m, view.ahead_m, view.n_along)


def surface_triangles(n_along: int) -> NDArray[np.uint32]:
    """Triangles of a 2 x n_along strip (vertex 2i at y = -w, 2i + 1 at y = +w)."""
    i = np.arange(n_along - 1, dtype=np.uint32)
    a, b, c, d = 2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3
    return np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)])


def surface_vertices(waves: WaveField, view: View3D, t_s: NDArray[np.float64],
                     x_m: NDArray[np.float64], x_origin_m: NDArray[np.float64] | float = 0.0
                     ) -> tuple[NDArray[np.float32], NDArray[np.uint8], NDArray[np.float64]]:
    """Sheets at times ``t_s`` around ``x_m``: vertex positions (n, 2 n_along, 3; x from
    ``x_origin_m``), colours (n, 2 n_along, 4) and the sea under the aircraft (n,).

    The sea is long-crested along x (constant across track), so two rows describe it."""
    xi = surface_offsets_m(view)
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    x = np.atleast_1d(np.asarray(x_m, dtype=float))
    eta = surface_eta_m(waves, t, x, np.append(xi, 0.0))
    eta, under = eta[:, :-1], eta[:, -1]
    n, m = eta.shape
    pos = np.empty((n, 2 * m, 3), dtype=np.float32)
    pos[:, 0::2, 0] = pos[:, 1::2, 0] = (x - x_origin_m)[:, None] + xi[None, :]
    pos[:, 0::2, 1], pos[:, 1::2, 1] = -view.half_width_m, view.half_width_m
    pos[:, 0::2, 2] = pos[:, 1::2, 2] = view.vertical_exaggeration * eta
    scale = max(2.0 * float(np.sqrt(np.sum(waves.amplitude_m ** 2))), 1e-9)  # ~ Hs / 2
    u = np.clip(0.5 + 0.5 * np.repeat(eta, 2, axis=1) / scale, 0.0, 1.0)[..., None]
    deep, crest = np.array([10.0, 50.0, 110.0]), np.array([120.0, 200.0, 235.0])
    col = np.empty((n, 2 * m, 4), dtype=np.uint8)
    col[..., :3] = (deep * (1.0 - u) + crest * u).astype(np.uint8)
    col[..., 3] = 235
    return pos, col, under


def aircraft_quaternions(theta_rad: NDArray[np.float64]) -> NDArray[np.float32]:
    """xyzw quaternions of a nose-up pitch ``theta_rad`` in x-forward, y-left, z-up axes."""
    half = -0.5 * np.asarray(theta_rad, dtype=float)
    q = np.zeros((len(half), 4), dtype=np.float32)
    q[:, 1], q[:, 3] = np.sin(half), np.cos(half)
    return q


def _grid_indices(t_s: NDArray[np.float64], next_t_s: float, rate_hz: float
                  ) -> tuple[NDArray[np.intp], float]:
    """Rows of the first frame at or after each multiple of 1/rate_hz from ``next_t_s``,
    and the next multiple to look for."""
    if len(t_s) == 0 or t_s[-1] < next_t_s:
        return np.zeros(0, np.intp), next_t_s
    period = 1.0 / rate_hz
    grid = next_t_s + period * np.arange(int(math.floor((t_s[-1] - next_t_s) / period)) + 1)
    idx = np.unique(np.searchsorted(t_s, grid - 1e-9))
    idx = idx[idx < len(t_s)]
    return idx, float(grid[-1] + period)


# ---- computation: events and modes ----------------------------------------------------------

def scheduled_events(scenario: PaperScenario, t_end_s: float,
                     start_text: str = "flight start") -> list[Event]:
    """What the scenario schedules, up to ``t_end_s``: flight start, descent start and end."""
    ev: list[Event] = [(0.0, "INFO", start_text)]
    if t_end_s >= scenario.cruise_s:
        ev.append((scenario.cruise_s, "INFO",
                   f"descent start: h_d {scenario.initial_h_m:g} m -> {scenario.final_h_m:g} m "
                   f"over {scenario.descent_s:g} s"))
    if t_end_s >= scenario.cruise_s + scenario.descent_s:
        ev.append((scenario.cruise_s + scenario.descent_s, "INFO",
                   f"descent end: holding h_d = {scenario.final_h_m:g} m"))
    return ev


def flight_events(scenario: PaperScenario, t_end_s: float, outcome: str,
                  summary: dict[str, Any] | None = None, start_text: str = "flight start",
                  extra: Iterable[Event] = ()) -> list[Event]:
    """The scheduled events reached, the end with its outcome and, for an impact or a lost
    link, that event; plus ``extra`` (later: commands, ACKs, parameter changes)."""
    s = summary or {}
    ev = scheduled_events(scenario, t_end_s, start_text)
    if outcome == "impact":
        ev.append((t_end_s, "CRITICAL", f"IMPACT with the sea surface at t = {t_end_s:.2f} s"))
    elif outcome == "link_lost":
        ev.append((t_end_s, "ERROR", f"LINK LOST on the plant link at t = {t_end_s:.2f} s"))
    elif outcome not in ("completed",):
        ev.append((t_end_s, "ERROR", f"{outcome.replace('_', ' ')} at t = {t_end_s:.2f} s"))
    text = f"end: {outcome.upper()} after {t_end_s:.2f} s"
    if isinstance(s.get("accuracy"), float) and math.isfinite(s.get("rmse_m", math.inf)):
        text += (f"; accuracy (3 % band) {100 * s['accuracy']:.2f} %, RMSE "
                 f"{s['rmse_m']:.4f} m, max |h - h_d| {s['max_error_m']:.4f} m")
    ev.append((t_end_s, "INFO" if outcome == "completed" else "ERROR", text))
    ev.extend(extra)
    return sorted(ev, key=lambda e: e[0])


def mode_changes(scenario: PaperScenario, t_end_s: float, outcome: str,
                 events: Iterable[Event] = ()) -> list[tuple[float, str]]:
    """The mode lane: AUTO's scenario phases (cruise, descent, hold), any "mode X" event (a
    GUIDED stretch suspends the phases), and the outcome when it is not a completion."""
    phases = [(0.0, "cruise"), (scenario.cruise_s, "descent"),
              (scenario.cruise_s + scenario.descent_s, "hold")]
    marks: list[tuple[float, int, str]] = [(t, 0, p) for t, p in phases if t <= t_end_s]
    marks += [(t, 1, text.split()[1]) for t, _, text in events
              if text.startswith("mode ") and len(text.split()) > 1]
    marks.sort(key=lambda m: (m[0], m[1]))
    out: list[tuple[float, str]] = []
    mode, phase = "AUTO", "cruise"
    for t, kind, v in marks:
        if kind == 0:
            phase = v
        else:
            mode = v
        state = f"AUTO: {phase}" if mode == "AUTO" else mode
        if not out or out[-1][1] != state:
            out.append((t, state))
    if outcome != "completed":
        out.append((t_end_s, outcome.upper()))
    return out


# ---- logging --------------------------------------------------------------------------------

def new_recording(label: str, recording_id: str | None = None) -> rr.RecordingStream:
    """A recording stream of its own (never the global one)."""
    return rr.RecordingStream(APP_ID, recording_id=recording_id or None)


def software_versions() -> dict[str, str]:
    out = {}
    for dist in ("seaskim", "rerun-sdk", "pymavlink", "numpy"):
        try:
            out[dist.replace("-", "_")] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist.replace("-", "_")] = "not installed"
    return out


def _any_values(d: dict[str, Any]) -> rr.AnyValues:
    clean: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, bool):
            clean[k] = str(v).lower()
        elif isinstance(v, (int, float, str)):
            clean[k] = float(v) if isinstance(v, int) else v
        elif v is not None:
            clean[k] = json.dumps(v, default=str)
    return rr.AnyValues(**clean)


def spec_properties(spec: FlightSpec) -> dict[str, Any]:
    sc = spec.scenario
    sea = sea_state(spec.sea_level, spec.preset)
    return {"controller": spec.controller, "sea_level": spec.sea_level, "preset": spec.preset,
            "encounter": spec.encounter, "seed": spec.seed, "key": spec.key(),
            "sensor_rate_hz": spec.sensor_rate_hz, "physics_rate_hz": spec.physics_rate_hz,
            "cruise_speed_m_s": spec.cruise_speed_m_s, "duration_s": sc.duration_s,
            "initial_h_m": sc.initial_h_m, "final_h_m": sc.final_h_m, "cruise_s": sc.cruise_s,
            "descent_s": sc.descent_s, "hs_m": sea.hs_m, "fp_hz": sea.fp_hz}


def _tint(base: tuple[int, int, int], run_index: int | None, j: int) -> tuple[int, int, int]:
    if run_index is None:
        return base
    palette = ((66, 165, 245), (255, 167, 38), (102, 187, 106), (239, 83, 80),
               (171, 71, 188), (38, 198, 218), (255, 238, 88), (141, 110, 99))
    c = np.array(palette[run_index % len(palette)], float)
    c = c + (255.0 - c) * min(0.2 * j, 0.6)
    return (int(c[0]), int(c[1]), int(c[2]))


class FlightLogger:
    """Logs one run's series batches (in time order) under ``prefix`` to ``rec``."""

    def __init__(self, rec: rr.RecordingStream, prefix: str = "", label: str = "",
                 waves: WaveField | None = None, view: View3D | None = View3D(),
                 run_index: int | None = None) -> None:
        self.rec = rec
        self.prefix = prefix.rstrip("/")
        self.label = label
        self.waves = waves
        self.view = view
        self.run_index = run_index
        self.rows = 0
        self.t_end_s = 0.0
        self._styled: set[str] = set()
        self._next_surface_t = 0.0
        self._next_pose_t = 0.0
        self._next_trail_t = 0.0
        self._trail = np.zeros((0, 4))  # t, x, y, z of trail samples
        self._sent: set[tuple[str, float, str, str]] = set()  # events and modes already out

    def path(self, entity: str) -> str:
        return f"{self.prefix}/{entity}"

    def begin(self, properties: dict[str, dict[str, Any]] | None = None) -> None:
        """Static parts: properties, view coordinates, the aircraft's shape, the sea's mesh
        topology."""
        for name, values in (properties or {}).items():
            self.rec.send_property(name if not self.label else f"{self.label}/{name}",
                                   _any_values(values))
        if self.view is not None:
            v = self.view
            self.rec.log(self.path("world"), rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
            s = v.aircraft_scale
            self.rec.log(self.path("world/aircraft/body"), rr.Boxes3D(
                half_sizes=np.array([[1.5, 0.2, 0.2], [0.3, 2.5, 0.04], [0.2, 0.8, 0.03],
                                     [0.2, 0.03, 0.4]]) * s,
                centers=np.array([[0.0, 0.0, 0.0], [0.2, 0.0, 0.05], [-1.3, 0.0, 0.1],
                                  [-1.3, 0.0, 0.4]]) * s,
                colors=[(245, 245, 245), (200, 200, 200), (200, 200, 200), (229, 57, 53)],
                fill_mode="solid"), static=True)
            self.rec.log(self.path("world/aircraft/nose"), rr.Arrows3D(
                vectors=[[3.0 * s, 0.0, 0.0]], origins=[[1.5 * s, 0.0, 0.0]],
                colors=[(255, 202, 40)]), static=True)
            if self.waves is not None:
                # only the topology is static: static vertex positions would hide the
                # time-varying ones
                self.rec.log(self.path("world/sea"), rr.Mesh3D.from_fields(
                    triangle_indices=surface_triangles(v.n_along)), static=True)

    def _style(self, p: Plot) -> None:
        if p.entity in self._styled:
            return
        names = [f"{self.label}: {n}" if self.label else n for n in p.names]
        colors = [_tint(c, self.run_index, j) for j, c in enumerate(p.colors)]
        widths = list(p.widths or (1.6,) * len(p.names))
        self.rec.log(self.path(p.entity), rr.SeriesLines(names=names, colors=colors,
                                                         widths=widths), static=True)
        self._styled.add(p.entity)

    def log_series(self, series: Series) -> None:
        """One batch of rows (SIGNALS names, at least ``t_s``), later than the previous one."""
        t = np.asarray(series["t_s"], dtype=float)
        if len(t) == 0:
            return
        time_col = rr.TimeColumn(SIM_TIME, duration=sim_time_ns(t))
        for p, values in plot_columns(series):
            self._style(p)
            self.rec.send_columns(self.path(p.entity), indexes=[time_col],
                                  columns=rr.Scalars.columns(scalars=values))
        ends = rr.TimeColumn(SIM_TIME, duration=sim_time_ns(t[[0, -1]]))
        for p, limits in LIMITS:
            if all(k in series for k in p.needs):
                self._style(p)
                self.rec.send_columns(self.path(p.entity), indexes=[ends],
                                      columns=rr.Scalars.columns(scalars=np.array(
                                          [limits, limits], dtype=float)))
        if self.view is not None and all(k in series for k in ("x_m", "h_cal_m", "theta_rad")):
            self._log_3d(series, t)
        self.rows += len(t)
        self.t_end_s = float(t[-1])

    def _log_3d(self, s: Series, t: NDArray[np.float64]) -> None:
        v = self.view
        assert v is not None
        zs = v.vertical_exaggeration
        # x of the drawing: along-track distance from the aircraft (follow_aircraft) or
        # from the start
        x_draw = s["x_m"] - s["x_m"] if v.follow_aircraft else s["x_m"]
        idx, self._next_pose_t = _grid_indices(t, self._next_pose_t, v.pose_rate_hz)
        if len(idx):
            xyz = np.column_stack([x_draw[idx], np.zeros(len(idx)), zs * s["h_cal_m"][idx]])
            self.rec.send_columns(
                self.path("world/aircraft"),
                indexes=[rr.TimeColumn(SIM_TIME, duration=sim_time_ns(t[idx]))],
                columns=rr.Transform3D.columns(translation=xyz.astype(np.float32),
                                               quaternion=aircraft_quaternions(
                                                   s["theta_rad"][idx])))
        tidx, self._next_trail_t = _grid_indices(t, self._next_trail_t, v.trail_rate_hz)
        if len(tidx):
            new = np.column_stack([t[tidx], s["x_m"][tidx], np.zeros(len(tidx)),
                                   zs * s["h_cal_m"][tidx]])
            self._trail = np.concatenate([self._trail, new])
        sidx, self._next_surface_t = _grid_indices(t, self._next_surface_t, v.surface_rate_hz)
        if len(sidx) == 0:
            return
        ts = t[sidx]
        times = [rr.TimeColumn(SIM_TIME, duration=sim_time_ns(ts))]
        # fixed-length trails (the oldest sample repeated before there is enough history):
        # one (n, L, 3) array, which rerun converts in one go
        n_trail = max(int(round(v.trail_s * v.trail_rate_hz)), 1)
        hi = np.searchsorted(self._trail[:, 0], ts, side="right")
        take = np.clip(hi[:, None] - n_trail + np.arange(n_trail)[None, :], 0, None)
        pts = self._trail[take, 1:] if len(self._trail) else np.zeros((len(ts), n_trail, 3))
        now = np.column_stack([x_draw[sidx], np.zeros(len(ts)), zs * s["h_cal_m"][sidx]])
        pts[:, :, 0] -= (s["x_m"][sidx] - x_draw[sidx])[:, None]
        strips = np.concatenate([pts, now[:, None, :]], axis=1).astype(np.float32)
        self.rec.send_columns(self.path("world/trail"), indexes=times,
                              columns=rr.LineStrips3D.columns(strips=strips).partition(
                                  [1] * len(ts)))
        self._trail = self._trail[self._trail[:, 0] >= ts[-1] - v.trail_s]
        if self.waves is None:
            return
        pos, col, under = surface_vertices(self.waves, v, ts, s["x_m"][sidx],
                                           s["x_m"][sidx] - x_draw[sidx])
        n_v = pos.shape[1]
        self.rec.send_columns(self.path("world/sea"), indexes=times,
                              columns=rr.Mesh3D.columns(
                                  vertex_positions=pos.reshape(-1, 3),
                                  vertex_colors=col.reshape(-1, 4)).partition(
                                      [n_v] * len(ts)))
        x, zc = x_draw[sidx], zs * s["h_cal_m"][sidx]
        drop = np.zeros((len(ts), 2, 3), np.float32)
        drop[:, :, 0] = x[:, None]
        drop[:, 0, 2], drop[:, 1, 2] = zc, zs * under
        self.rec.send_columns(self.path("world/height_line"), indexes=times,
                              columns=rr.LineStrips3D.columns(strips=drop).partition(
                                  [1] * len(ts)))

    def log_events(self, events: Sequence[Event], timeline: str = SIM_TIME) -> None:
        """Events as a TextLog lane (sorted by time; one already logged is not repeated)."""
        ev = sorted((e for e in events if ("event", *e) not in self._sent), key=lambda e: e[0])
        if not ev:
            return
        self._sent.update(("event", *e) for e in ev)
        t = np.array([e[0] for e in ev], dtype=float)
        self.rec.send_columns(self.path("events"),
                              indexes=[rr.TimeColumn(timeline, duration=sim_time_ns(t))],
                              columns=rr.TextLog.columns(text=[e[2] for e in ev],
                                                         level=[e[1] for e in ev]))

    def log_modes(self, changes: Sequence[tuple[float, str]], timeline: str = SIM_TIME) -> None:
        """The mode lane as StateChange rows (one already logged is not repeated)."""
        changes = [c for c in changes if ("mode", c[0], c[1], "") not in self._sent]
        if not changes:
            return
        self._sent.update(("mode", c[0], c[1], "") for c in changes)
        t = np.array([c[0] for c in changes], dtype=float)
        self.rec.send_columns(self.path("mode"),
                              indexes=[rr.TimeColumn(timeline, duration=sim_time_ns(t))],
                              columns=rr.StateChange.columns(state=[c[1] for c in changes]))


def _batches(series: Series, batch_s: float) -> Iterator[Series]:
    t = series["t_s"]
    if len(t) == 0:
        return
    edges = np.searchsorted(t, np.arange(t[0], t[-1] + batch_s, batch_s), side="left")
    edges = np.unique(np.append(edges, len(t)))
    lo = 0
    for hi in edges[1:]:
        yield {k: v[lo:hi] for k, v in series.items()}
        lo = int(hi)


def log_flight(rec: rr.RecordingStream, series: Series, spec: FlightSpec | None,
               outcome: str, *, summary: dict[str, Any] | None = None,
               events: Sequence[Event] = (), view: View3D | None = View3D(),
               prefix: str = "", label: str = "", run_index: int | None = None,
               batch_s: float = 60.0, source: str = "gcs fly",
               blueprint: bool = True) -> FlightLogger:
    """A whole flight to ``rec``: properties, series (in ``batch_s`` batches), 3D, events,
    modes, and (``blueprint``) the default layout."""
    waves = flight_waves(spec) if (spec is not None and view is not None) \
        else None
    log = FlightLogger(rec, prefix=prefix, label=label, waves=waves, view=view,
                       run_index=run_index)
    if blueprint:
        rec.send_blueprint(review_blueprint([prefix], with_3d=view is not None, duration_s=(
            spec.scenario.duration_s if spec is not None else None)))
    log.begin(run_properties(spec, source, summary))
    for batch in _batches(series, batch_s):
        log.log_series(batch)
    finish_flight(log, spec, outcome, summary, events)
    return log


def run_properties(spec: FlightSpec | None, source: str, summary: dict[str, Any] | None
                   ) -> dict[str, dict[str, Any]]:
    props: dict[str, dict[str, Any]] = {"software": software_versions() | {"source": source}}
    if spec is not None:
        props["run"] = spec_properties(spec)
        props["params"] = dict(spec.param_set())
    if summary:
        props["summary"] = {k: v for k, v in summary.items()
                            if isinstance(v, (int, float, str, bool))}
    return props


def _scenario_start(spec: FlightSpec | None) -> tuple[PaperScenario, str]:
    scenario = spec.scenario if spec is not None else PaperScenario()
    start = "flight start" if spec is None else (
        f"flight start: {spec.controller} over sea level {spec.sea_level} ({spec.preset}, "
        f"{spec.encounter}), seed {spec.seed}")
    return scenario, start


def log_progress(log: FlightLogger, spec: FlightSpec | None,
                 events: Sequence[Event] = ()) -> None:
    """While flying: the scheduled events and mode changes reached so far, and ``events``."""
    scenario, start = _scenario_start(spec)
    ev = scheduled_events(scenario, log.t_end_s, start) + list(events)
    log.log_events(ev)
    log.log_modes(mode_changes(scenario, log.t_end_s, "completed", ev))


def finish_flight(log: FlightLogger, spec: FlightSpec | None, outcome: str,
                  summary: dict[str, Any] | None, events: Sequence[Event] = ()) -> None:
    """Events, modes and the outcome properties once the flight's rows are in."""
    scenario, start = _scenario_start(spec)
    ev = flight_events(scenario, log.t_end_s, outcome, summary, start, events)
    log.log_events(ev)
    log.log_modes(mode_changes(scenario, log.t_end_s, outcome, ev))
    name = "outcome" if not log.label else f"{log.label}/outcome"
    log.rec.send_property(name, _any_values({"outcome": outcome, "frames": log.rows,
                                             "sim_time_s": log.t_end_s}))


def log_result(rec: rr.RecordingStream, result: FlightResult, **kw: Any) -> FlightLogger:
    """An in-process :func:`gcs_tools.flight.fly` result to ``rec``."""
    return log_flight(rec, result.series, result.spec, result.outcome,
                      summary=result.metrics(), **kw)


# ---- I/O: gcs sim folders --------------------------------------------------------------------

def spec_from_sim_args(args: Any) -> FlightSpec:
    """The FlightSpec a ``gcs sim`` command line flies (for the wave field and properties)."""
    params = []
    for text in getattr(args, "param", []) or []:
        name, _, value = text.partition("=")
        try:
            params.append((name, float(value)))
        except ValueError:
            pass
    return FlightSpec(controller=args.controller, sea_level=args.sea_state, preset=args.preset,
                      encounter=args.encounter, seed=args.seed,
                      scenario=PaperScenario(duration_s=args.duration),
                      sensor_rate_hz=args.rate, physics_rate_hz=args.physics_rate,
                      params=tuple(params))


def spec_from_summary(summary: dict[str, Any]) -> FlightSpec | None:
    """The FlightSpec of a finished ``gcs sim`` folder (summary.json), if it says enough."""
    try:
        return FlightSpec(controller=str(summary["controller"]),
                          sea_level=int(summary["sea_state"]), preset=summary["preset"],
                          encounter=summary["encounter"], seed=int(summary["seed"]),
                          scenario=PaperScenario(duration_s=float(summary.get(
                              "duration_s", summary.get("sim_time_s", 708.0)) or 708.0)))
    except (KeyError, TypeError, ValueError):
        return None


def _load_json(p: Path) -> dict[str, Any]:
    try:
        return dict(json.loads(p.read_text()))
    except (OSError, ValueError):
        return {}


def sim_outcome(out: Path) -> tuple[str, dict[str, Any]]:
    """Outcome of a ``gcs sim`` folder: summary.json, else the plant's, else "interrupted"."""
    summary = _load_json(out / "summary.json")
    if "outcome" in summary:
        return str(summary["outcome"]), summary
    plant = _load_json(out / "plant_summary.json")
    return str(plant.get("outcome", "interrupted")), summary


def sim_series(out: Path) -> Series:
    """The merged records of a ``gcs sim`` folder (what survives any crash)."""
    from gcs_tools.sim import merged_series

    return merged_series(out)


def write_sim_rrd(out: Path, spec: FlightSpec | None, rrd: Path | None = None,
                  view: View3D | None = View3D(), recording_id: str | None = None) -> Path:
    """``out``/flight.rrd from a ``gcs sim`` folder's records and summaries."""
    rrd = rrd or out / "flight.rrd"
    outcome, summary = sim_outcome(out)
    spec = spec or spec_from_summary(summary)
    series = sim_series(out)
    rec = new_recording(spec.key() if spec else out.name, recording_id)
    rec.save(rrd)
    if spec is not None:
        rec.send_recording_name(f"gcs sim {spec.key()}")
    log_flight(rec, series, spec, outcome, summary=summary, view=view, source="gcs sim")
    rec.flush()
    rec.disconnect()
    return rrd


@dataclass
class _Pending:
    truth: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    dbg: dict[str, NDArray[np.float64]] = field(default_factory=dict)


def _cat(a: dict[str, NDArray[np.float64]], b: dict[str, NDArray[np.float64]]
         ) -> dict[str, NDArray[np.float64]]:
    if not a:
        return b
    if not b or len(next(iter(b.values()))) == 0:
        return a
    return {k: np.concatenate([a[k], b[k]]) for k in a}


def _take(d: dict[str, NDArray[np.float64]], sel: NDArray[np.bool_]
          ) -> dict[str, NDArray[np.float64]]:
    return {k: v[sel] for k, v in d.items()}


class SimRecordTail:
    """The rows of a running ``gcs sim`` read so far, joined like
    :func:`gcs_tools.sim.merged_series` (a frame waits until the autopilot's row for it
    is on disk too, or the flight is over)."""

    def __init__(self, out: Path) -> None:
        self.truth = RecordTail(out / "plant_truth")
        self.dbg = RecordTail(out / "autopilot_debug")
        self._p = _Pending()

    def read(self, final: bool = False) -> Series | None:
        from gcs_tools.sim import merge_records

        self._p.truth = _cat(self._p.truth, self.truth.read_new())
        self._p.dbg = _cat(self._p.dbg, self.dbg.read_new())
        tr = self._p.truth
        if not tr or len(tr["time_usec"]) == 0:
            return None
        dbg = self._p.dbg
        if not dbg and self.dbg.columns is None and not final:
            return None
        if not dbg:
            from autopilot.vehicle import DEBUG_COLUMNS

            dbg = {c: np.zeros(0) for c in DEBUG_COLUMNS}
        last = dbg["time_usec"][-1] if len(dbg["time_usec"]) else -math.inf
        ready = np.ones(len(tr["time_usec"]), bool) if final else tr["time_usec"] <= last
        if not ready.any():
            return None
        done = _take(tr, ready)
        series = merge_records(done, dbg)
        self._p.truth = _take(tr, ~ready)
        # the autopilot's rows of frames still to come stay for the next call
        self._p.dbg = _take(dbg, dbg["time_usec"] > done["time_usec"][-1])
        return series


def lower_priority(nice: int = 19) -> None:
    """Nice this thread (Linux: per thread; rerun's worker threads started from it inherit
    it), so the logging only takes CPU time the lockstep processes leave idle."""
    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), nice)
    except (AttributeError, OSError):
        pass


class SimRerun:
    """The rerun side of one ``gcs sim`` flight, run from a thread of the gcs process.

    It tails the flight's record files (the lockstep processes never wait for it) and sends
    ~``period_s`` batches to ``OUT/flight.rrd`` (``file``), and also to a viewer
    (``connect`` URL, or ``serve``: a ``rerun --serve-web`` on 127.0.0.1 it starts). The file
    grows as the flight goes (a killed gcs leaves what was sent, readable with
    ``RrdReader(...).stream()``); :meth:`finish` drains the rest, adds the events, modes and
    outcome, and closes it with its footer. ``gcs review OUT`` rebuilds it from the records.
    """

    def __init__(self, out: Path, spec: FlightSpec, kind: str = "file", url: str = "",
                 web_port: int = 9090, grpc_port: int = 9876, view: View3D | None = View3D(),
                 period_s: float = 1.0) -> None:
        self.out, self.spec, self.kind = out, spec, kind
        self.url, self.web_port, self.grpc_port = url, web_port, grpc_port
        self.view, self.period_s = view, period_s
        self.rrd = out / "flight.rrd"
        self.tail = SimRecordTail(out)
        self.logger: FlightLogger | None = None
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
        rec.send_blueprint(review_blueprint([""], with_3d=self.view is not None,
                                            duration_s=self.spec.scenario.duration_s))
        rec.send_recording_name(f"gcs sim {self.spec.key()}")
        waves = flight_waves(self.spec) if self.view is not None else None
        log = FlightLogger(rec, waves=waves, view=self.view)
        log.begin(run_properties(self.spec, f"gcs sim ({self.kind})", None))
        return log

    def _pump(self, final: bool) -> None:
        s = self.tail.read(final)
        if s is not None and self.logger is not None:
            self.logger.log_series(s)
            log_progress(self.logger, self.spec)
            self.batches += 1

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
        if self.error is None:
            self._pump(True)
        outcome, summary = sim_outcome(self.out)
        finish_flight(self.logger, self.spec, outcome, summary)
        self.logger.rec.flush()
        self.logger.rec.disconnect()

    def stop_server(self) -> None:
        if self.server is not None:
            stop_server(self.server)
            self.server = None


# ---- I/O: a rerun server on 127.0.0.1 -------------------------------------------------------

def rerun_cli() -> str:
    """The ``rerun`` executable of the SDK wheel (the binary itself, not the Python launcher
    script, so that stopping it stops the server)."""
    try:
        import rerun_cli

        exe = Path(rerun_cli.__file__).with_name("rerun")
        if exe.exists():
            return str(exe)
    except ImportError:
        pass
    return shutil.which("rerun") or "rerun"


def start_server(web_port: int, grpc_port: int, files: Sequence[Path] = ()) -> subprocess.Popen[
        bytes]:
    """``rerun --serve-web`` bound to 127.0.0.1 (the in-process server binds every interface),
    serving ``files`` or proxying what SDKs send to ``grpc_port``."""
    for port in (web_port, grpc_port):
        if _listening(port):
            raise RuntimeError(f"127.0.0.1:{port} is taken (another rerun server?): choose "
                               "other ports")
    argv = [rerun_cli(), "--serve-web", "--bind", "127.0.0.1", "--port", str(grpc_port),
            "--web-viewer-port", str(web_port), *map(str, files)]
    # its log goes to a file: an unread pipe would fill and stall the server
    log = tempfile.TemporaryFile()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=log)
    try:
        _wait_port(proc, grpc_port if not files else web_port)
    except RuntimeError as e:
        stop_server(proc)
        log.seek(0)
        raise RuntimeError(f"{e}: {log.read().decode(errors='replace').strip()[-400:]}") from e
    except BaseException:  # Ctrl-C while it starts: no server left behind
        stop_server(proc)
        raise
    return proc


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


def _wait_port(proc: subprocess.Popen[bytes], port: int, timeout_s: float = 15.0) -> None:
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if proc.poll() is not None:
            raise RuntimeError(f"rerun server exited with code {proc.returncode}")
        if _listening(port):
            return
        time.sleep(0.05)
    raise RuntimeError(f"rerun server did not listen on 127.0.0.1:{port} in {timeout_s:.0f} s")


def stop_server(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(5.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def hold(seconds: float | None, what: str) -> None:
    if seconds is not None and seconds <= 0.0:
        return
    try:
        print(f"gcs: {what}; " + ("press Ctrl-C to stop" if seconds is None
                                  else f"for {seconds:g} s"), file=sys.stderr, flush=True)
        t_end = math.inf if seconds is None else time.monotonic() + seconds
        while time.monotonic() < t_end:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass


# ---- computation + I/O: MAVLink logs -----------------------------------------------------------

@dataclass
class Column:
    """Rows of one entity from a MAVLink log: log time (us), optional vehicle time (us)."""

    names: tuple[str, ...]
    log_us: list[int] = field(default_factory=list)
    vehicle_us: list[int] = field(default_factory=list)
    values: list[tuple[float, ...]] = field(default_factory=list)

    def add(self, log_us: int, vehicle_us: int | None, *values: float) -> None:
        self.log_us.append(log_us)
        self.vehicle_us.append(-1 if vehicle_us is None else vehicle_us)
        self.values.append(tuple(float(v) for v in values))


@dataclass
class TlogData:
    columns: dict[str, Column] = field(default_factory=dict)
    events: list[tuple[int, str, str]] = field(default_factory=list)  # (log us, level, text)
    modes: list[tuple[int, str]] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)

    def col(self, entity: str, *names: str) -> Column:
        if entity not in self.columns:
            self.columns[entity] = Column(tuple(names))
        return self.columns[entity]


_SEVERITY = {0: "CRITICAL", 1: "CRITICAL", 2: "CRITICAL", 3: "ERROR", 4: "WARN", 5: "INFO",
             6: "INFO", 7: "DEBUG"}

ALTITUDE_ENTITIES: tuple[str, ...] = (
    "height/odometry_m", "height/local_position_m", "height/altitude_m", "height/global_alt_m",
    "height/vfr_alt_m")
"""Entities that hold altitude samples of a log (and DISTANCE_SENSOR's height/distance_sensor_m/
<id>): every message of those kinds is one row, at its log time."""


def tlog_columns(messages: Iterable[tuple[int, Any]]) -> TlogData:
    """MAVLink messages (log time us, pymavlink message) -> per-entity rows, events, modes.

    Our plant link (ODOMETRY, LOCAL_POSITION_NED, HIL_ACTUATOR_CONTROLS: docs/protocol.md)
    and what other vehicles send (ALTITUDE, GLOBAL_POSITION_INT, VFR_HUD, ATTITUDE,
    DISTANCE_SENSOR, NAMED_VALUE_FLOAT, STATUSTEXT, HEARTBEAT modes). Every message is a row:
    nothing is resampled or deduplicated (a retransmitted frame is two rows)."""
    d = TlogData()
    last_mode: dict[int, str] = {}
    for t_us, m in messages:
        kind = m.get_type()
        d.counts[kind] = d.counts.get(kind, 0) + 1
        if kind == "ODOMETRY":
            vt = int(m.time_usec)
            d.col("height/odometry_m", "-z (ODOMETRY: radar height for seaskim)").add(
                t_us, vt, -m.z)
            w, y = m.q[0], m.q[2]
            d.col("attitude/pitch_deg", "pitch_deg (ODOMETRY q)").add(
                t_us, vt, math.degrees(2.0 * math.atan2(y, w)))
            d.col("attitude/q_deg_s", "pitchspeed_deg_s (ODOMETRY)").add(
                t_us, vt, math.degrees(m.pitchspeed))
        elif kind == "LOCAL_POSITION_NED":
            vt = int(m.time_boot_ms) * 1000
            d.col("height/local_position_m", "-z (LOCAL_POSITION_NED: h_cal for seaskim)").add(
                t_us, vt, -m.z)
            d.col("speed/v_m_s", "speed_m_s (LOCAL_POSITION_NED)").add(
                t_us, vt, math.hypot(m.vx, m.vz))
            d.col("attitude/flight_path_deg", "gamma_deg (LOCAL_POSITION_NED)").add(
                t_us, vt, math.degrees(math.atan2(-m.vz, m.vx)))
        elif kind == "HIL_ACTUATOR_CONTROLS":
            vt = int(m.time_usec)
            d.col("controls/thrust_n", "thrust_n (controls[0] x 800 N)", "thrust_max_n").add(
                t_us, vt, m.controls[0] * THRUST_FULL_SCALE_N, THRUST_MAX_N)
            d.col("controls/elevator_deg", "elevator_deg (controls[1] x 30 deg)",
                  "elevator_max_deg", "elevator_min_deg").add(
                t_us, vt, math.degrees(m.controls[1] * ELEVATOR_FULL_SCALE_RAD),
                ELEVATOR_MAX_DEG, -ELEVATOR_MAX_DEG)
        elif kind == "ALTITUDE":
            d.col("height/altitude_m", "altitude_amsl", "altitude_local", "altitude_relative",
                  "altitude_terrain", "bottom_clearance", "altitude_monotonic").add(
                t_us, int(m.time_usec), m.altitude_amsl, m.altitude_local, m.altitude_relative,
                m.altitude_terrain, m.bottom_clearance, m.altitude_monotonic)
        elif kind == "GLOBAL_POSITION_INT":
            d.col("height/global_alt_m", "alt_m (GLOBAL_POSITION_INT, MSL)",
                  "relative_alt_m").add(t_us, int(m.time_boot_ms) * 1000, m.alt / 1000.0,
                                        m.relative_alt / 1000.0)
        elif kind == "VFR_HUD":
            d.col("height/vfr_alt_m", "alt_m (VFR_HUD)").add(t_us, None, m.alt)
            d.col("speed/vfr_m_s", "airspeed_m_s", "groundspeed_m_s", "climb_m_s").add(
                t_us, None, m.airspeed, m.groundspeed, m.climb)
            d.col("controls/throttle_pct", "throttle_pct (VFR_HUD)").add(t_us, None, m.throttle)
        elif kind == "ATTITUDE":
            vt = int(m.time_boot_ms) * 1000
            d.col("attitude/attitude_deg", "roll_deg", "pitch_deg", "yaw_deg").add(
                t_us, vt, math.degrees(m.roll), math.degrees(m.pitch), math.degrees(m.yaw))
            d.col("attitude/rates_deg_s", "rollspeed_deg_s", "pitchspeed_deg_s",
                  "yawspeed_deg_s").add(t_us, vt, math.degrees(m.rollspeed),
                                        math.degrees(m.pitchspeed), math.degrees(m.yawspeed))
        elif kind == "DISTANCE_SENSOR":
            d.col(f"height/distance_sensor_m/{int(m.id)}", f"distance_m (sensor {int(m.id)})").add(
                t_us, int(m.time_boot_ms) * 1000, m.current_distance / 100.0)
        elif kind == "NAMED_VALUE_FLOAT":
            name = str(m.name).rstrip("\x00").strip() or "unnamed"
            safe = "".join(c if c.isalnum() or c in "_-" else "_" for c in name)
            d.col(f"named/{safe}", name).add(t_us, int(m.time_boot_ms) * 1000, m.value)
        elif kind == "STATUSTEXT":
            d.events.append((t_us, _SEVERITY.get(int(m.severity), "INFO"),
                             str(m.text).rstrip("\x00")))
        elif kind == "HEARTBEAT":
            from pymavlink import mavutil

            if int(m.type) == mavutil.mavlink.MAV_TYPE_GCS:
                continue
            mode = mavutil.mode_string_v10(m)
            src = int(m.get_srcSystem())
            if last_mode.get(src) != mode:
                last_mode[src] = mode
                d.modes.append((t_us, mode))
    return d


def read_tlog(path: Path) -> Iterator[tuple[int, Any]]:
    """(log time us, message) of every message in a .tlog, read with pymavlink."""
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(str(path), robust_parsing=True)
    try:
        while True:
            m = conn.recv_msg()
            if m is None:
                return
            if m.get_type() == "BAD_DATA":
                continue
            yield int(round(m._timestamp * 1e6)), m
    finally:
        conn.close()


def log_tlog(rec: rr.RecordingStream, data: TlogData, label: str = "") -> None:
    """TlogData to ``rec``: ``log_time`` (the tlog's timestamps) on every row, and
    ``vehicle_time`` (the message's own time: simulation time for seaskim) where it has one."""
    prefix = ""
    for entity, c in data.columns.items():
        lo = np.asarray(c.log_us, dtype=np.int64)
        idx = [rr.TimeColumn(LOG_TIME, timestamp=(lo * 1000).astype("datetime64[ns]"))]
        vt = np.asarray(c.vehicle_us, dtype=np.int64)
        if len(vt) and (vt >= 0).all():
            idx.append(rr.TimeColumn(VEHICLE_TIME, duration=(vt * 1000).astype(
                "timedelta64[ns]")))
        rec.log(f"{prefix}/{entity}", rr.SeriesLines(names=list(c.names)), static=True)
        rec.send_columns(f"{prefix}/{entity}", indexes=idx,
                         columns=rr.Scalars.columns(scalars=np.array(c.values, dtype=float)))
    first = min((c.log_us[0] for c in data.columns.values() if c.log_us), default=None)
    last = max((c.log_us[-1] for c in data.columns.values() if c.log_us), default=None)
    ev = list(data.events)
    if first is not None and last is not None:
        ev += [(first, "INFO", f"log start ({label})" if label else "log start"),
               (last, "INFO", "log end: " + ", ".join(f"{k} x{n}" for k, n in
                                                      sorted(data.counts.items())))]
    ev.sort(key=lambda e: e[0])
    if ev:
        t = (np.array([e[0] for e in ev], np.int64) * 1000).astype("datetime64[ns]")
        rec.send_columns("/events", indexes=[rr.TimeColumn(LOG_TIME, timestamp=t)],
                         columns=rr.TextLog.columns(text=[e[2] for e in ev],
                                                    level=[e[1] for e in ev]))
    if data.modes:
        t = (np.array([m[0] for m in data.modes], np.int64) * 1000).astype("datetime64[ns]")
        rec.send_columns("/mode", indexes=[rr.TimeColumn(LOG_TIME, timestamp=t)],
                         columns=rr.StateChange.columns(state=[m[1] for m in data.modes]))


def tlog_to_rrd(tlog: Path, rrd: Path) -> TlogData:
    """A MAVLink .tlog to an .rrd with the review blueprint; ValueError (and no file) when the
    log holds no MAVLink message."""
    data = tlog_columns(read_tlog(tlog))
    if not data.counts:
        raise ValueError(f"{tlog} holds no MAVLink message (not a .tlog?)")
    rec = new_recording(tlog.stem)
    rec.save(rrd)
    rec.send_recording_name(f"MAVLink log {tlog.name}")
    rec.send_blueprint(review_blueprint([""], with_3d=False, named_values=True,
                                        timeline=LOG_TIME))
    rec.send_property("software", _any_values(software_versions() | {"source": str(tlog)}))
    rec.send_property("log", _any_values({k: float(v) for k, v in data.counts.items()}))
    log_tlog(rec, data, tlog.name)
    rec.flush()
    rec.disconnect()
    return data


# ---- I/O: overlays of several runs -------------------------------------------------------------

def run_label(out: Path, summary: dict[str, Any], taken: set[str]) -> str:
    """A unique entity-path-safe label for a run folder."""
    spec = spec_from_summary(summary)
    base = spec.key() if spec is not None else out.name
    base = "".join(c if c.isalnum() or c in "_-" else "_" for c in base) or "run"
    label, i = base, 2
    while label in taken:
        label, i = f"{base}_{i}", i + 1
    taken.add(label)
    return label


def compare_rrd(dirs: Sequence[Path], rrd: Path, labels: Sequence[str] | None = None) -> list[str]:
    """Several ``gcs sim`` folders overlaid in one recording (one entity prefix per run)."""
    rec = new_recording("compare")
    rec.save(rrd)
    rec.send_recording_name("compare: " + ", ".join(d.name for d in dirs))
    taken: set[str] = set()
    used: list[str] = []
    for i, d in enumerate(dirs):
        outcome, summary = sim_outcome(d)
        label = labels[i] if labels else run_label(d, summary, taken)
        used.append(label)
        log_flight(rec, sim_series(d), spec_from_summary(summary), outcome, summary=summary,
                   view=None, prefix=f"/{label}", label=label, run_index=i,
                   source=f"gcs sim {d}", blueprint=False)
    rec.send_blueprint(review_blueprint([f"/{x}" for x in used], with_3d=False))
    rec.flush()
    rec.disconnect()
    return used


def compare_series_rrd(runs: Sequence[tuple[str, Series, FlightSpec | None, str]], rrd: Path
                       ) -> None:
    """Series in memory (label, series, spec, outcome) overlaid in one recording."""
    rec = new_recording("compare")
    rec.save(rrd)
    for i, (label, series, spec, outcome) in enumerate(runs):
        log_flight(rec, series, spec, outcome, view=None, prefix=f"/{label}", label=label,
                   run_index=i, blueprint=False)
    rec.send_blueprint(review_blueprint([f"/{r[0]}" for r in runs], with_3d=False))
    rec.flush()
    rec.disconnect()


def reproduce_rrd(runs: Sequence[tuple[dict[str, Any], Series]], rrd: Path) -> list[str]:
    """``gcs reproduce --rrd``: its kept (seed-0, downsampled) flights overlaid, one prefix
    per run key; ``runs`` are (JSON run object, series)."""
    items = []
    for run, series in runs:
        spec = spec_from_summary(run)
        items.append((str(run["key"]), series, spec, str(run.get("outcome", "completed"))))
    compare_series_rrd(items, rrd)
    return [i[0] for i in items]


def serve_rrd(rrd: Path, web_port: int = 9090, grpc_port: int = 9876,
              hold_s: float | None = None) -> int:
    """Serve an .rrd with the web viewer on 127.0.0.1 until Ctrl-C (or ``hold_s``)."""
    try:
        server = start_server(web_port, grpc_port, [rrd])
    except KeyboardInterrupt:
        return 0
    try:
        hold(hold_s, f"serving {rrd}: open http://127.0.0.1:{web_port}/?url=rerun%2Bhttp%3A%2F%2F"
                     f"127.0.0.1%3A{grpc_port}%2Fproxy")
    finally:
        stop_server(server)
    return 0
