"""Logging to a ``rr.RecordingStream`` the caller owns: :class:`FlightLogger` takes series
batches in time order (``send_columns``); :func:`log_flight` logs one whole flight."""

from __future__ import annotations

import importlib.metadata
import json
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr
from numpy.typing import NDArray

from autopilot.params import ParamSet
from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightResult, FlightSpec
from gcs_tools.review.blueprint import review_blueprint
from gcs_tools.review.events import (
    failsafe_events,
    flight_events,
    mode_changes,
    scheduled_events,
)
from gcs_tools.review.plots import (
    APP_ID,
    LIMITS,
    SIM_TIME,
    Event,
    Plot,
    Series,
    envelope_limits,
    excursion_stretches,
    excursion_text,
    optional_panels,
    plot_columns,
    sim_time_ns,
    thrust_limits,
)
from gcs_tools.review.scene import (
    DEFAULT_VIEW,
    View3D,
    aircraft_quaternions,
    flight_waves,
    grid_indices,
    surface_triangles,
    surface_vertices,
)
from seaskim.envelope import EnvelopeLimits
from seaskim.outcomes import Outcome
from sitl_plant.waves import WaveField, sea_state

MAX_EXCURSION_EVENTS = 50
"""Envelope excursions listed one by one in the event log; later ones are only plotted."""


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


def _clean(d: dict[str, Any]) -> dict[str, Any]:
    clean: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, bool):
            clean[k] = str(v).lower()
        elif isinstance(v, (int, float, str)):
            clean[k] = float(v) if isinstance(v, int) else v
        elif v is not None:
            clean[k] = json.dumps(v, default=str)
    return clean


def any_values(d: dict[str, Any]) -> rr.AnyValues:
    return rr.AnyValues(**_clean(d))


def property_values(group: str, d: dict[str, Any]) -> rr.AnyValues:
    """One group of recording properties as one component named ``group``: a struct of its
    keys (booleans as "true"/"false", integers as floats, other values as JSON).

    Not a component per key: rerun's file sink (0.41) keeps in memory, until the file is
    closed, a footer entry for every chunk with a column for every component of the
    recording, so ~100 flat properties cost ~4 kB for each chunk of a flight (~39 a batch)
    and the gcs grew with the flight; as five structs, ~0.6 kB a chunk (docs/benchmarks.md,
    2026-12-24)."""
    return rr.AnyValues(**{group: pa.array([_clean(d)])})


def spec_properties(spec: FlightSpec) -> dict[str, Any]:
    sc = spec.scenario
    sea = sea_state(spec.sea_level, spec.preset)
    return {"controller": spec.controller, "sea_level": spec.sea_level, "preset": spec.preset,
            "encounter": spec.encounter, "seed": spec.seed, "key": spec.key(),
            "sensor_rate_hz": spec.sensor_rate_hz, "physics_rate_hz": spec.physics_rate_hz,
            "cruise_speed_m_s": spec.cruise_speed_m_s, "duration_s": sc.duration_s,
            "initial_h_m": sc.initial_h_m, "final_h_m": sc.final_h_m, "cruise_s": sc.cruise_s,
            "descent_s": sc.descent_s, "hs_m": sea.hs_m, "fp_hz": sea.fp_hz,
            "radar_beam_deg": spec.beam_deg, "radar_latency_s": spec.altimeter.latency_s,
            "radar_noise_m": spec.altimeter.noise_std_m, "ins_noise_m": spec.ins.h_noise_std_m,
            "ins_vz_noise_m_s": spec.ins.vz_noise_std_m_s,
            "ins_bias_drift_m_sqrt_s": spec.ins.h_bias_drift_m_sqrt_s,
            "wave_cutoff_fp": spec.wave_cutoff_fp, "n_wave_components": spec.n_wave_components,
            **honest_properties(spec)}


def honest_properties(spec: FlightSpec) -> dict[str, Any]:
    """The honest plant a flight flies (sitl_plant.honest), resolved."""
    hp = spec.honest_plant()
    return {"wind_u19_5_m_s": hp.wind_u19_5_m_s, "turbulence": hp.turbulence,
            "servo_rate_deg_s": hp.servo_rate_deg_s, "thrust_tau_s": hp.thrust_tau_s,
            "thrust_max_n": hp.thrust_max_n if hp.thrust_max_n is not None else float("nan"),
            "dispersion": hp.dispersion, "wave_spread_s": hp.wave_spread_s,
            "heading_deg": spec.plant_config().heading_deg}


def _tint(base: tuple[int, int, int], run_index: int | None, j: int) -> tuple[int, int, int]:
    if run_index is None:
        return base
    palette = ((66, 165, 245), (255, 167, 38), (102, 187, 106), (239, 83, 80),
               (171, 71, 188), (38, 198, 218), (255, 238, 88), (141, 110, 99))
    c = np.array(palette[run_index % len(palette)], float)
    c = c + (255.0 - c) * min(0.2 * j, 0.6)
    return (int(c[0]), int(c[1]), int(c[2]))


class FlightLogger:
    """Logs one run's series batches (in time order) under ``prefix`` to ``rec``; the
    envelope's limits lines and excursion events use ``envelope`` (the plant's
    ``PlantConfig.envelope``; default ``EnvelopeLimits()``)."""

    def __init__(self, rec: rr.RecordingStream, prefix: str = "", label: str = "",
                 waves: WaveField | None = None, view: View3D | None = DEFAULT_VIEW,
                 run_index: int | None = None, envelope: EnvelopeLimits | None = None,
                 thrust_max_n: float | None = None) -> None:
        self.rec = rec
        self.envelope = envelope or EnvelopeLimits()
        self._limits = ((LIMITS if thrust_max_n is None else thrust_limits(thrust_max_n))
                        + envelope_limits(self.envelope))
        self._outside_at_end = False  # the last frame logged was outside the envelope
        self.excursions = 0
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
        self.panels: set[str] = set()  # the optional review panels logged so far

    def path(self, entity: str) -> str:
        return f"{self.prefix}/{entity}"

    def begin(self, properties: dict[str, dict[str, Any]] | None = None) -> None:
        """Static parts: properties, view coordinates, the aircraft's shape, the sea's mesh
        topology."""
        for name, values in (properties or {}).items():
            if values:
                self.rec.send_property(name if not self.label else f"{self.label}/{name}",
                                       property_values(name, values))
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
        for p, limits in self._limits:
            if all(k in series for k in p.needs):
                self._style(p)
                self.rec.send_columns(self.path(p.entity), indexes=[ends],
                                      columns=rr.Scalars.columns(scalars=np.array(
                                          [limits, limits], dtype=float)))
        if self.view is not None and all(k in series for k in ("x_m", "h_cal_m", "theta_rad")):
            self._log_3d(series, t)
        if "envelope_mask" in series:
            self._log_excursions(t, series["envelope_mask"])
        self.panels.update(optional_panels(series))
        self.rows += len(t)
        self.t_end_s = float(t[-1])

    def _log_excursions(self, t: NDArray[np.float64], mask: NDArray[np.float64]) -> None:
        """A WARN event where each stretch outside the envelope starts (the first
        :data:`MAX_EXCURSION_EVENTS`, then one note); a stretch open at the previous batch's
        end is not a new one."""
        ev: list[Event] = []
        for i, t0, _, bits in excursion_stretches(t, mask):
            if i == 0 and self._outside_at_end:
                continue
            self.excursions += 1
            if self.excursions <= MAX_EXCURSION_EVENTS:
                ev.append((t0, "WARN", "envelope excursion: "
                           + excursion_text(bits, self.envelope)))
            elif self.excursions == MAX_EXCURSION_EVENTS + 1:
                ev.append((t0, "INFO", f"more than {MAX_EXCURSION_EVENTS} envelope "
                           "excursions: the later ones are in envelope/excursions only"))
        self._outside_at_end = bool(len(mask)) and bool(np.nan_to_num(mask[-1]))
        self.log_events(ev)

    def _log_3d(self, s: Series, t: NDArray[np.float64]) -> None:
        v = self.view
        assert v is not None
        zs = v.vertical_exaggeration
        # x of the drawing: along-track distance from the aircraft (follow_aircraft) or
        # from the start
        x_draw = s["x_m"] - s["x_m"] if v.follow_aircraft else s["x_m"]
        idx, self._next_pose_t = grid_indices(t, self._next_pose_t, v.pose_rate_hz)
        if len(idx):
            xyz = np.column_stack([x_draw[idx], np.zeros(len(idx)), zs * s["h_cal_m"][idx]])
            self.rec.send_columns(
                self.path("world/aircraft"),
                indexes=[rr.TimeColumn(SIM_TIME, duration=sim_time_ns(t[idx]))],
                columns=rr.Transform3D.columns(translation=xyz.astype(np.float32),
                                               quaternion=aircraft_quaternions(
                                                   s["theta_rad"][idx])))
        tidx, self._next_trail_t = grid_indices(t, self._next_trail_t, v.trail_rate_hz)
        if len(tidx):
            new = np.column_stack([t[tidx], s["x_m"][tidx], np.zeros(len(tidx)),
                                   zs * s["h_cal_m"][tidx]])
            self._trail = np.concatenate([self._trail, new])
        sidx, self._next_surface_t = grid_indices(t, self._next_surface_t, v.surface_rate_hz)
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
               events: Sequence[Event] = (), view: View3D | None = DEFAULT_VIEW,
               prefix: str = "", label: str = "", run_index: int | None = None,
               batch_s: float = 60.0, source: str = "gcs fly",
               blueprint: bool = True) -> FlightLogger:
    """A whole flight to ``rec``: properties, series (in ``batch_s`` batches), 3D, events,
    modes, and (``blueprint``) the default layout."""
    waves = flight_waves(spec) if (spec is not None and view is not None) \
        else None
    log = FlightLogger(rec, prefix=prefix, label=label, waves=waves, view=view,
                       run_index=run_index,
                       envelope=spec.plant_config().envelope if spec is not None else None,
                       thrust_max_n=(spec.plant_config().plant_airframe_nominal.thrust_max_n
                                     if spec is not None else None))
    if blueprint:
        rec.send_blueprint(review_blueprint([prefix], with_3d=view is not None, duration_s=(
            spec.scenario.duration_s if spec is not None else None),
            optional=optional_panels(series)))
    log.begin(run_properties(spec, source, summary))
    for batch in _batches(series, batch_s):
        log.log_series(batch)
    params = spec.param_set() if spec is not None else ParamSet()
    events = [*events, *failsafe_events(series, params, events)]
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
    log.log_modes(mode_changes(scenario, log.t_end_s, Outcome.COMPLETED, ev))


def finish_flight(log: FlightLogger, spec: FlightSpec | None, outcome: str,
                  summary: dict[str, Any] | None, events: Sequence[Event] = ()) -> None:
    """Events, modes and the outcome properties once the flight's rows are in."""
    scenario, start = _scenario_start(spec)
    ev = flight_events(scenario, log.t_end_s, outcome, summary, start, events)
    log.log_events(ev)
    log.log_modes(mode_changes(scenario, log.t_end_s, outcome, ev))
    name = "outcome" if not log.label else f"{log.label}/outcome"
    log.rec.send_property(name, property_values("outcome", {
        "outcome": outcome, "frames": log.rows, "sim_time_s": log.t_end_s}))


def log_result(rec: rr.RecordingStream, result: FlightResult, **kw: Any) -> FlightLogger:
    """An in-process :func:`gcs_tools.flight.fly` result to ``rec``."""
    return log_flight(rec, result.series, result.spec, result.outcome,
                      summary=result.metrics(), **kw)
