"""The autopilot's core without sockets: controller, reference, and the plant-link lockstep.

``PlantLinkEndpoint.on_datagram(bytes) -> reply bytes | None`` is the whole plant-link
protocol: a new stamp steps the controller once; the same stamp again (a retransmit or a
duplicate) returns the cached reply without stepping; a slightly older stamp is a late
(reordered) copy and is dropped. A new session id (ODOMETRY.reset_counter) or a stamp far
in the past means a new simulation, so the vehicle resets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray
from pymavlink.dialects.v20 import common as mavlink

from autopilot import _endpoint, preview
from autopilot.control import Command, Controller, Debug
from autopilot.failsafes import FailsafeEvent, GcsLoss, change_texts
from autopilot.failsafes import failsafe_summary as failsafe_summary  # re-exported
from autopilot.laws import LAWS
from autopilot.laws._failsafe import FS_GCS
from autopilot.mission import MissionRunner
from autopilot.params import ParamSet
from autopilot.reference import HeightReference, PaperScenario
from seaskim import _codec, wire
from seaskim._jit import fast_entry
from seaskim.modes import MODES
from seaskim.preview_wire import PreviewCodec
from seaskim.wire import DecodedSensors

LAW_FIELDS: tuple[str, ...] = tuple(dict.fromkeys(
    name for cls in LAWS.values() for name in cls.debug_fields))
"""Every registered law's ``Debug.extra`` names (their union, in CTRL_TYPE order): one record
column each, NaN on the frames of a law that does not have it. Fixed names rather than
positional ``extra_i`` columns, so a law changed in flight (CTRL_TYPE) needs no side table."""

STEP_COLUMNS: tuple[str, ...] = _endpoint.DEBUG_HEAD_COLUMNS[-7:]
"""Per-step values of the controller facade: the radar validity (1/0), HGT_MODE flown (0
follow, 1 mean, 2 clearance), the sea estimator's eta, mean surface and Hs (NaN in follow
unless the radar failsafe is armed), the failsafes active (bits, 1: the radar's) and whether
the radar sample was used (1/0: a return, and healthy with FS_RADAR_ENABLE)."""
assert STEP_COLUMNS == ("radar_valid", "height_mode", "eta_est_m", "eta_mean_m", "hs_est_m",
                        "failsafe", "radar_healthy")

DEBUG_EXTRA_COLUMNS: tuple[str, ...] = STEP_COLUMNS + LAW_FIELDS
"""The record columns after the thrust/elevator ones: :func:`debug_extras` gives their values."""

DEBUG_COLUMNS = _endpoint.DEBUG_HEAD_COLUMNS + LAW_FIELDS
"""The autopilot's debug record (``_endpoint.debug_row`` fills a row)."""

_NO_LAW_FIELDS = (math.nan,) * len(LAW_FIELDS)
_SLOTS: dict[tuple[str, ...], tuple[int, ...]] = {}


def debug_extras(fields: tuple[str, ...], d: Debug) -> tuple[float, ...]:
    """The values of :data:`DEBUG_EXTRA_COLUMNS` for one step's ``d``, whose ``extra`` is named
    by ``fields`` (``Controller.debug_fields`` of the law that made it): the step's values,
    then each of :data:`LAW_FIELDS` (NaN where the law has no such field)."""
    head = (1.0 if d.radar_valid else 0.0, float(d.height_mode), d.eta_est_m, d.eta_mean_m,
            d.hs_est_m, float(d.failsafe), 1.0 if d.radar_healthy else 0.0)
    extra = d.extra
    if not extra:
        return head + _NO_LAW_FIELDS
    slots = _SLOTS.get(fields)
    if slots is None:
        slots = _SLOTS[fields] = tuple(LAW_FIELDS.index(f) for f in fields)
    if LAW_FIELDS[:len(fields)] == fields:  # the first columns (ndoab-lift, bs-lift)
        return head + extra + _NO_LAW_FIELDS[len(extra):]
    row = list(_NO_LAW_FIELDS)
    for i, v in zip(slots, extra):  # noqa: B905 (extra is named by fields, one each)
        row[i] = v
    return head + tuple(row)


_STEPPED, _DUPLICATE, _STEP, _RESET = (_endpoint.ACT_STEPPED, _endpoint.ACT_DUPLICATE,
                                       _endpoint.ACT_STEP, _endpoint.ACT_RESET)
_COUNT_FIELDS = (*wire._COUNTER_FIELDS, "out_of_range")  # _endpoint.decode_sensors_into's
assert len(_COUNT_FIELDS) == _endpoint.N_COUNTS
assert _endpoint.N_ROW_HEAD + len(LAW_FIELDS) == len(DEBUG_COLUMNS)

STALE_WINDOW_FRAMES = 50
"""Within one session, a stamp at most this many frames older than the last one is a late
copy, not a restart."""


_FAILSAFE_COLUMN = DEBUG_COLUMNS.index("failsafe")


class VehicleEvent(NamedTuple):
    """Something the vehicle says (STATUSTEXT on the GCS link, at its severity)."""

    t_s: float
    text: str
    severity: int = mavlink.MAV_SEVERITY_INFO


def failsafe_changes(t_s: NDArray[np.float64], failsafe: NDArray[np.float64]
                     ) -> list[FailsafeEvent]:
    """The changes of a flight's ``failsafe`` record column (NaN rows, frames without an
    autopilot row, skipped), as :attr:`Vehicle.failsafe_log` has them."""
    out, prev = [], 0
    for t, f in zip(t_s.tolist(), failsafe.tolist(), strict=True):
        if f == f and int(f) != prev:
            out.append(FailsafeEvent(t, int(f)))
            prev = int(f)
    return out


class CommandRefused(ValueError):
    """An altitude or mode request the vehicle will not take (the message says why)."""


class Vehicle:
    """Controller + height reference, stepped once per sensor frame; takes GCS requests."""

    def __init__(self, params: ParamSet, scenario: PaperScenario, frame_dt_s: float) -> None:
        self.params = params
        self.scenario = scenario
        self.frame_dt_s = frame_dt_s
        self.controller = Controller(params)
        self.reference: HeightReference = scenario.reference()
        self.mode = "AUTO"
        self._last: tuple[DecodedSensors, Command, Debug] | None = None
        self._stepped = False  # a step ran since the start or the last reset
        self._wire_version = -1  # wire_args' prepared state
        self._wire_table: NDArray[np.float64] | None = None
        self._wire_args: tuple[Any, ...] = ()
        self._decoded = np.zeros(_endpoint.N_DECODED)  # step_wire's sensors (SI)
        self.debug_row = np.full(len(DEBUG_COLUMNS), math.nan)
        """The last :meth:`step_wire`'s record row (DEBUG_COLUMNS)."""
        self._slots_key: tuple[str, ...] | None = None
        self._law_slots = np.zeros(0, np.int64)
        self.events: list[VehicleEvent] = []  # for STATUSTEXT / logs
        self.failsafe = 0
        """The failsafes active after the last step (bits, ``Debug.failsafe``)."""
        self.failsafe_log: list[FailsafeEvent] = []
        """Each change of :attr:`failsafe` (a reset clears it without one)."""
        self._step_failsafe = 0  # the controller's bits of the last step
        self._own_failsafe = 0  # the vehicle's own (FS_GCS)
        self.gcs_loss = GcsLoss()
        """The GCS failsafe's state (:meth:`gcs_heard`, :meth:`gcs_check`)."""
        self.mission: MissionRunner | None = None  # an uploaded mission: AUTO flies it

    @property
    def t_s(self) -> float:
        """Simulation time of the last sensor frame (0 before the first)."""
        if self._last is not None:
            return self._last[0].t_s
        return float(self._decoded[0]) if self._stepped else 0.0

    @property
    def last(self) -> tuple[DecodedSensors, Command, Debug] | None:
        """The last step's sensors, command and debug record (None before the first step);
        built on demand after :meth:`step_wire`, which keeps them in arrays."""
        if self._last is None and self._stepped:
            cmd, dbg = self.controller.result()
            self._last = (DecodedSensors._make(self._decoded.tolist()), cmd, dbg)
        return self._last

    @last.setter
    def last(self, value: tuple[DecodedSensors, Command, Debug] | None) -> None:
        self._last = value
        self._stepped = value is not None

    def reset(self) -> None:
        self.controller.reset()
        self.reference = self.scenario.reference()
        self.mode = "AUTO"
        self.last = None
        self.failsafe = self._own_failsafe
        self._step_failsafe = 0
        if self.mission is not None:
            self.mission.set_current(0)
        self.events.append(VehicleEvent(0.0, "simulation (re)started: controller and "
                                             "reference reset"))

    def step(self, s: DecodedSensors) -> tuple[Command, Debug]:
        if self.mission is not None and self.mode == "AUTO":
            for seq in self.mission.update(s.t_s, s.x_m, s.v_m_s, self.reference,
                                           self.params["ALT_RATE_MAX"]):
                self.events.append(VehicleEvent(s.t_s, f"mission item {seq} reached"))
        ref = self.reference.at(s.t_s)
        cmd, dbg = self.controller.update(s, ref, self.frame_dt_s)
        self.last = (s, cmd, dbg)
        self._step_failsafe = dbg.failsafe
        if dbg.failsafe | self._own_failsafe != self.failsafe:
            self._failsafe_changed(s.t_s, dbg.failsafe)
        return cmd, dbg

    def _failsafe_changed(self, t_s: float, failsafe: int) -> None:
        """Log a change of the failsafes active and say it (autopilot/failsafes.py)."""
        failsafe |= self._own_failsafe
        if failsafe == self.failsafe:
            return
        self.failsafe_log.append(FailsafeEvent(t_s, failsafe))
        for severity, text in change_texts(self.failsafe, failsafe, self.params):
            self.events.append(VehicleEvent(t_s, text, severity))
        self.failsafe = failsafe

    def gcs_heard(self, now: float) -> None:
        """A ground-station heartbeat at wall time ``now`` (the GCS failsafe's clock)."""
        if self.gcs_loss.heard(now):
            self._own_failsafe &= ~FS_GCS
            self._failsafe_changed(self.t_s, self._step_failsafe)

    def gcs_check(self, now: float) -> None:
        """The GCS failsafe at wall time ``now`` (FS_LONG_ACTN after FS_LONG_TIMEOUT without a
        ground-station heartbeat, once one was heard): continue, hold (GUIDED at the height
        commanded now) or climb (GUIDED to FS_CLIMB_HGT; both within ALT_FLOOR/ALT_CEIL)."""
        action = self.gcs_loss.update(now, self.params)
        if action is None:
            return
        self._own_failsafe |= FS_GCS
        self._failsafe_changed(self.t_s, self._step_failsafe)
        p = self.params
        if action == "hold":  # the height commanded now, as PX4's Hold loiters where it is
            h = float(self.reference.at(self.t_s)[0])
            self.command_height(max(p["ALT_FLOOR"], min(h, p["ALT_CEIL"])))
        elif action == "climb":
            self.command_height(max(p["ALT_FLOOR"], min(p["FS_CLIMB_HGT"], p["ALT_CEIL"])))

    def step_wire(self, values: NDArray[np.float64], reply: NDArray[np.uint8], seq: int,
                  sysid: int, compid: int, key: NDArray[np.uint8] = _codec.NO_KEY,
                  sig: NDArray[np.int64] = _codec.NO_SIG) -> int:
        """:meth:`step` on a frame's wire values (``_endpoint.decode_sensors_into``), in one
        compiled call (``_endpoint.step_reply``) that also frames the HIL_ACTUATOR_CONTROLS
        reply into ``reply`` (its length returned; signed when ``key`` is a key:
        ``wire.LinkSigning``'s arrays) and fills :attr:`debug_row`."""
        if self.mission is not None and self.mode == "AUTO":
            s = DecodedSensors(*wire.decoded_values(int(values[0]), *values[1:10].tolist()))
            for item in self.mission.update(s.t_s, s.x_m, s.v_m_s, self.reference,
                                            self.params["ALT_RATE_MAX"]):
                self.events.append(VehicleEvent(s.t_s, f"mission item {item} reached"))
        core, table, h0, decoded, row, slots = self.wire_args()
        n = _endpoint.step_reply(values, self.frame_dt_s, core, table, h0, decoded, row, slots,
                                 reply, seq, sysid, compid, key, sig)
        self.wire_stepped()
        return int(n)

    def wire_args(self) -> tuple[Any, ...]:
        """The compiled step's arguments after the wire values and the frame period (see
        ``_endpoint.step_reply``): the controller's record configured for the current
        parameters, the reference's table and initial height, the step's sensor, record row
        and law-column arrays. Prepared again only after a parameter change or a new
        reference."""
        table, h0 = self.reference.table()
        if self.params.version != self._wire_version or table is not self._wire_table:
            core = self.controller.core()
            fields = self.controller.debug_fields
            if fields != self._slots_key:
                self._law_slots = np.array([LAW_FIELDS.index(f) for f in fields], np.int64)
                self._slots_key = fields
            self._wire_args = (core, table, h0, self._decoded, self.debug_row,
                               self._law_slots)
            self._wire_version, self._wire_table = self.params.version, table
        return self._wire_args

    @property
    def wire_fast(self) -> bool:
        """Whether a frame's step needs no Python first (no mission update due)."""
        return self.mission is None or self.mode != "AUTO"

    def wire_stepped(self) -> None:
        """A compiled step ran on this vehicle's arrays: :attr:`last` is built from them; a
        change of the failsafes is logged and said."""
        self._last, self._stepped = None, True
        failsafe = int(self.debug_row[_FAILSAFE_COLUMN])
        self._step_failsafe = failsafe
        if self._own_failsafe:  # the record says the vehicle's own bits too
            self.debug_row[_FAILSAFE_COLUMN] = float(failsafe | self._own_failsafe)
        if failsafe | self._own_failsafe != self.failsafe:
            self._failsafe_changed(float(self._decoded[0]), failsafe)

    def command_height(self, h_m: float) -> float:
        """Fly to height ``h_m`` above the surface along a smooth quintic (switches to GUIDED).

        Raises CommandRefused for NaN/inf or a height outside [ALT_FLOOR, ALT_CEIL]; then
        nothing changes. Returns the manoeuvre's duration (s). Repeating a command is harmless.
        """
        p = self.params
        if not math.isfinite(h_m):
            raise CommandRefused(f"altitude {h_m!r} is not a finite number")
        if not p["ALT_FLOOR"] <= h_m <= p["ALT_CEIL"]:
            raise CommandRefused(f"altitude {h_m:g} m outside [{p['ALT_FLOOR']:g}, "
                                 f"{p['ALT_CEIL']:g}] m (ALT_FLOOR/ALT_CEIL)")
        was = self.reference.target_h_m
        duration = self.reference.retarget(self.t_s, h_m, p["ALT_RATE_MAX"])
        if self.mode != "GUIDED":
            self.mode = "GUIDED"
            self.events.append(VehicleEvent(self.t_s, "mode GUIDED"))
        if was != h_m:
            self.events.append(VehicleEvent(self.t_s, f"new height {h_m:g} m, reached in "
                                                      f"{duration:.0f} s"))
        return duration

    def set_mode(self, mode: str) -> None:
        """AUTO: rejoin the scenario's final height smoothly; GUIDED: hold the current target."""
        if mode not in MODES:
            raise CommandRefused(f"unknown mode {mode!r} (modes: {', '.join(MODES)})")
        if mode == self.mode:
            return
        if mode == "AUTO" and self.mission is not None:
            self.mission.resume()  # the current item's move starts again at the next step
        elif mode == "AUTO":
            self.reference.retarget(self.t_s, self.scenario.final_h_m, self.params["ALT_RATE_MAX"])
        self.mode = mode
        self.events.append(VehicleEvent(self.t_s, f"mode {mode}"))

    @property
    def target_h_m(self) -> float:
        return self.reference.target_h_m


@dataclass
class PlantLinkStats:
    steps: int = 0
    duplicates: int = 0
    resets: int = 0
    stale: int = 0
    gaps: int = 0
    counters: wire.LinkCounters = field(default_factory=wire.LinkCounters)


class PlantLinkEndpoint:
    """Autopilot side of the lockstep (see module doc): one compiled call a datagram
    (``_endpoint.on_frame``: decode, the lockstep rules, the step and the reply's bytes)."""

    def __init__(self, vehicle: Vehicle, sysid: int, compid: int, frame_us: int,
                 signing: wire.LinkSigning | None = None) -> None:
        self.vehicle = vehicle
        self.sysid, self.compid = sysid, compid
        self.frame_us = frame_us
        self.signing = signing  # plant-link signing: only frames signed with its key count
        self._stats = PlantLinkStats()
        self.stepped = False
        """Whether the last :meth:`on_datagram` stepped the vehicle (a new frame)."""
        self._ep = _endpoint.new_endpoint(frame_us, STALE_WINDOW_FRAMES * frame_us)
        self._reply = b""
        self._counts = np.zeros(_endpoint.N_COUNTS, np.int64)  # since the start
        self._values = np.full(_endpoint.N_VALUES, math.nan)
        self._out = np.zeros(_codec.DATAGRAM_BYTES, np.uint8)
        self._key, self._sig, self._streams = (
            (signing.key, signing.sig, signing.streams) if signing is not None
            else (_codec.NO_KEY, _codec.NO_SIG, _codec.NO_STREAMS))
        self.preview = PreviewCodec(sysid, compid, None if signing is None
                                    else signing.key.tobytes(), accept_sysid=sysid)
        """The forward-looking sensor's scans (seaskim.preview_wire; its ``counters``)."""
        self._pv_cfg = preview.PredictorParams().config()
        self._pv_state = preview.new_state()
        self._pv_pending: tuple[int, float, float, NDArray[np.float64]] | None = None
        self._frame = fast_entry(_endpoint.on_frame, b"", sysid, compid, self._key,
                                 self._streams, self._sig, self._counts, self._values,
                                 self._ep, True, vehicle.frame_dt_s, *vehicle.wire_args(),
                                 self._out)

    @property
    def stats(self) -> PlantLinkStats:
        """What the endpoint did so far (read off the compiled call's counts)."""
        st, ep = self._stats, self._ep[0]
        st.steps, st.duplicates, st.resets = int(ep["steps"]), int(ep["duplicates"]), int(
            ep["resets"])
        st.stale, st.gaps = int(ep["stale"]), int(ep["gaps"])
        self._sync_counters()
        return st

    def _sync_counters(self) -> None:
        for name, v in zip(_COUNT_FIELDS, self._counts.tolist(), strict=True):
            setattr(self._stats.counters, name, v)

    def on_datagram(self, data: bytes) -> bytes | None:
        self.stepped = False
        if type(data) is not bytes:  # the compiled entry takes bytes only
            data = bytes(data)
        if PreviewCodec.is_preview(data):  # a scan: used after the frame it was taken at
            if self._pv_pending is not None:
                self.preview.counters.unused += 1
            self._pv_pending = self.preview.decode(data)
            if self._pv_pending is not None:  # its frame stepped already: into the predictor
                self._preview_scan()  # now (else it waits for that frame; docs/protocol.md)
            return None
        v = self.vehicle
        out = self._out
        action, dropped = self._frame(data, self.sysid, self.compid, self._key, self._streams,
                                      self._sig, self._counts, self._values, self._ep,
                                      v.wire_fast, v.frame_dt_s, *v.wire_args(), out)
        if dropped:
            self._sync_counters()
        else:
            self._stats.counters.frames_ok = int(self._counts[0])
        if action == _STEPPED:
            v.wire_stepped()
        elif action == _DUPLICATE:
            return self._reply
        elif action == _STEP or action == _RESET:
            if action == _RESET:
                v.reset()
            ep = self._ep
            ep["len"] = v.step_wire(self._values, out, int(ep["seq"][0]), self.sysid,
                                    self.compid, self._key, self._sig)
            ep["seq"] = (ep["seq"] + 1) & 0xFF
            ep["steps"] += 1
        else:
            return None  # dropped, or a late copy
        self._reply = out[:int(self._ep["len"][0])].tobytes()
        self.stepped = True
        if action == _RESET:
            preview.predictor_reset(self._pv_state, v.controller.core()["s"]["pv"])
        if self._pv_pending is not None:
            self._preview_scan()
        return self._reply

    def _preview_scan(self) -> None:
        """The pending scan into the predictor if it was taken at the frame last stepped (at
        that frame's position and inertial height, before the next frame: what the
        in-process runner does); a scan for a later frame stays pending, one for an earlier
        frame is dropped."""
        assert self._pv_pending is not None
        stamp_us, r0, dr, z = self._pv_pending
        core = self.vehicle.controller.core()
        inp = core["inp"][0]
        if stamp_us != int(self._ep["last_us"][0]):
            if stamp_us < int(self._ep["last_us"][0]):
                self._pv_pending = None  # a scan for a frame gone by: dropped
                self.preview.counters.unused += 1
            return
        self._pv_pending = None
        preview.predictor_scan(self._pv_cfg, self._pv_state, core["s"]["pv"],
                               float(inp["t_s"]), float(inp["x_m"]), float(inp["h_cal_m"]),
                               r0, dr, z)

    @property
    def last_stamp_us(self) -> int:
        return int(self._ep["last_us"][0])
