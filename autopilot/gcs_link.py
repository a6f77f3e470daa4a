"""The autopilot as a MAVLink vehicle on the GCS link, without sockets (style rule 2).

``GcsLink.on_datagram(bytes, now, station)`` parses what a ground station sent and returns
the reply datagrams, for that station only; ``GcsLink.on_datagram_routed`` is the same with
the routes, adding what the other stations must see at once (the PARAM_VALUE of a
PARAM_SET, which the parameter protocol broadcasts). ``GcsLink.routed_telemetry(now)``
returns the streams that are due with where each goes (:mod:`autopilot.gcs_routes`:
broadcast, but a station's own SET_MESSAGE_INTERVAL, its parameter stream and its mission
upload are its own; ``telemetry(now)`` is the same frames without the routes). Time ``now``
is wall clock (monotonic seconds): heartbeats and link timeouts run in wall time even when
the simulation runs faster. docs/protocol.md ("GCS link") lists every message.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from importlib import metadata
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from autopilot.gcs_routes import Routed, Station, StreamRates
from autopilot.gcs_telemetry import telemetry_message
from autopilot.gcs_wire import GcsCounters, SigningMAVLink, Sink, param_id, signing_timestamp_now
from autopilot.gnss import HOME_LAT_DEG as HOME_LAT_DEG  # where home is (re-exported)
from autopilot.gnss import HOME_LON_DEG as HOME_LON_DEG
from autopilot.mission import Item, MissionProtocol, MissionRunner, mission_current
from autopilot.params import BY_NAME, TABLE, ParamError
from autopilot.protocol_version import MSG_ID as PROTOCOL_VERSION_ID
from autopilot.protocol_version import protocol_version
from autopilot.vehicle import CommandRefused, Vehicle
from seaskim import modes

M = mavlink

# Default stream rates (Hz); SET_MESSAGE_INTERVAL changes them.
DEFAULT_RATES_HZ: dict[int, float] = {
    M.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    M.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    M.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 10.0,
    M.MAVLINK_MSG_ID_GPS_RAW_INT: 5.0,
    M.MAVLINK_MSG_ID_ALTITUDE: 10.0,
    M.MAVLINK_MSG_ID_VFR_HUD: 4.0,
    M.MAVLINK_MSG_ID_ATTITUDE: 10.0,
    M.MAVLINK_MSG_ID_DISTANCE_SENSOR: 10.0,
    M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: 5.0,
    M.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
}
_MAX_RATE_HZ = 200.0


class GcsLink:
    """See module doc. One instance serves all ground stations on the link."""

    def __init__(self, vehicle: Vehicle, sysid: int = 1, compid: int = 1,
                 signing_key: bytes | None = None, heartbeat_timeout_s: float = 5.0) -> None:
        self.vehicle = vehicle
        self.sysid, self.compid = sysid, compid
        self._sink = Sink()
        self.mav = SigningMAVLink(self._sink, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        self.signing = signing_key is not None
        if signing_key is not None:
            self.mav.signing.secret_key = signing_key
            self.mav.signing.sign_outgoing = True
            self.mav.signing.link_id = 0
            self.mav.signing.allow_unsigned_callback = lambda mav, msg_id: False
            self.mav.signing.timestamp = signing_timestamp_now()
        self.counters = GcsCounters()
        self._text_id = 0
        self.rates = StreamRates(DEFAULT_RATES_HZ, _MAX_RATE_HZ)
        self._station: Station | None = None  # the station on_datagram is answering
        self._param_queues: dict[Station | None, list[int]] = {}
        self._broadcast: list[bytes] = []  # made outside a reply (statustext by the process)
        self._others: dict[Station, list[bytes]] = {}  # for all but the key (it has them)
        self._events_sent = 0
        self._heartbeat_timeout_s = heartbeat_timeout_s
        self.last_gcs_heartbeat: float | None = None
        self.gcs_connected = False
        self.log: list[str] = []  # human-readable event log (for the process's stderr)
        self.missions = MissionProtocol(
            self._send, lambda text: self.statustext(text, M.MAV_SEVERITY_WARNING),
            self._install_mission, lambda: self.vehicle.mission.items if self.vehicle.mission
            else [], lambda: (self.vehicle.params["ALT_FLOOR"], self.vehicle.params["ALT_CEIL"]),
            ALTITUDE_FRAMES, lambda: self._station)
        self._handlers: dict[int, Callable[[Any, float], None]] = {
            M.MAVLINK_MSG_ID_HEARTBEAT: self._on_heartbeat,
            M.MAVLINK_MSG_ID_PARAM_REQUEST_LIST: self._on_param_request_list,
            M.MAVLINK_MSG_ID_PARAM_REQUEST_READ: self._on_param_request_read,
            M.MAVLINK_MSG_ID_PARAM_SET: self._on_param_set,
            M.MAVLINK_MSG_ID_COMMAND_LONG: self._on_command,
            M.MAVLINK_MSG_ID_COMMAND_INT: self._on_command,
            M.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT: self._on_position_target,
            M.MAVLINK_MSG_ID_MISSION_ITEM: self._on_mission_item,
            M.MAVLINK_MSG_ID_MISSION_ITEM_INT: self._on_mission_item,
            M.MAVLINK_MSG_ID_MISSION_REQUEST_LIST: self.missions.on_request_list,
            M.MAVLINK_MSG_ID_MISSION_COUNT: self.missions.on_count,
            M.MAVLINK_MSG_ID_MISSION_REQUEST_INT: self.missions.on_request,
            M.MAVLINK_MSG_ID_MISSION_REQUEST: self.missions.on_request,
            M.MAVLINK_MSG_ID_MISSION_CLEAR_ALL: self.missions.on_clear_all,
            M.MAVLINK_MSG_ID_MISSION_ACK: self.missions.on_ack,
            M.MAVLINK_MSG_ID_MISSION_SET_CURRENT: self._on_mission_set_current,
            M.MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL: self._on_ftp,
            M.MAVLINK_MSG_ID_SET_MODE: self._on_set_mode_msg,
            M.MAVLINK_MSG_ID_TIMESYNC: self._on_timesync,
        }

    @property
    def intervals_s(self) -> dict[int, float]:
        """The default (broadcast) stream intervals (s) by message id."""
        return self.rates.default

    def forget(self, station: Station) -> None:
        """``station`` left the link (the process's peer table aged it out)."""
        self.rates.forget(station)
        self._param_queues.pop(station, None)

    # ------------------------------------------------------------------ input
    def on_datagram(self, data: bytes, now: float, station: Station | None = None
                    ) -> list[bytes]:
        """Handle one datagram from ``station``; returns the reply frames, for it alone
        (None: a caller with one station, or that does not tell them apart). Frames the
        other stations must see too wait for :meth:`routed_telemetry` (or are returned at
        once by :meth:`on_datagram_routed`)."""
        self._broadcast += self._take()  # not replies: they go to everyone
        self._station = station
        try:
            msgs = self.mav.parse_buffer(data) or []
        except Exception as e:  # noqa: BLE001 - MAVError (rare with robust_parsing) or worse
            self.counters.bad_data += 1
            self.counters.drop(str(e)[:40])
            msgs = []
        for msg in msgs:
            self._dispatch(msg, now)
        self._station = None
        return self._take()

    def on_datagram_routed(self, data: bytes, now: float, station: Station) -> list[Routed]:
        """:meth:`on_datagram` with where each frame goes: the replies to ``station``, then
        what every other station must see at once, to all but ``station`` (which has it in
        its replies): the PARAM_VALUE after a PARAM_SET (mavlink.io parameter protocol: "the
        recipient should broadcast the current value", set or refused) and the STATUSTEXT
        of a parameter change."""
        replies = self.on_datagram(data, now, station)
        out = [Routed(tuple(replies), station)] if replies else []
        return out + self._take_others()

    def _take_others(self) -> list[Routed]:
        out = [Routed(tuple(frames), None, frozenset({station}))
               for station, frames in self._others.items()]
        self._others = {}
        return out

    def _dispatch(self, msg: Any, now: float) -> None:
        if msg.get_type() == "BAD_DATA":
            reason = str(getattr(msg, "reason", "bad data"))
            if "signature" in reason.lower():
                self.counters.bad_signature += 1
            else:
                self.counters.bad_data += 1
            self.counters.drop(reason[:40])
            return
        self.counters.received += 1
        handler = self._handlers.get(msg.get_msgId())
        if handler is None:
            return
        ts = getattr(msg, "target_system", None)
        if ts is not None and ts not in (0, self.sysid):
            self.counters.wrong_target += 1
            return
        tc = getattr(msg, "target_component", None)
        if tc is not None and tc not in (0, self.compid):
            self.counters.wrong_target += 1
            return
        self._safe_call(handler, msg, now)

    def _safe_call(self, handler: Callable[[Any, float], None], msg: Any, now: float) -> None:
        """Run a handler; no input from a ground station may end the process. A handler that
        raises is counted (``handler_errors``); a command that was not yet answered gets
        COMMAND_ACK DENIED for a value it cannot use (NaN/inf/out of range: ValueError,
        OverflowError, TypeError) or FAILED for anything else, and a STATUSTEXT says why."""
        answered = self.counters.commands
        try:
            handler(msg, now)
        except Exception as e:  # noqa: BLE001 - the one place every handler failure lands
            self.counters.handler_errors += 1
            self.counters.drop(f"handler {type(e).__name__}"[:40])
            bad_value = isinstance(e, ValueError | OverflowError | TypeError)
            try:
                if self.counters.commands == answered and msg.get_msgId() in (
                        M.MAVLINK_MSG_ID_COMMAND_LONG, M.MAVLINK_MSG_ID_COMMAND_INT):
                    self._ack(msg, M.MAV_RESULT_DENIED if bad_value else M.MAV_RESULT_FAILED)
            except Exception:  # noqa: BLE001 - answering must not raise either
                self.counters.drop("answer failed")
            try:
                self.statustext(f"{msg.get_type()} refused: {e}"[:200], M.MAV_SEVERITY_WARNING)
            except Exception:  # noqa: BLE001
                self.counters.drop("statustext failed")

    def _send(self, msg: Any) -> None:
        self.mav.send(msg)

    def _send_to_all(self, send: Callable[[], None]) -> None:
        """What ``send()`` sends goes in the reply and to every other station (with station
        None, a caller that does not tell stations apart, the reply is all there is)."""
        first = len(self._sink.out)
        send()
        if self._station is not None:
            self._others.setdefault(self._station, []).extend(self._sink.out[first:])

    def _take(self) -> list[bytes]:
        out = self._sink.out
        self._sink.out = []
        return out

    def statustext(self, text: str, severity: int = M.MAV_SEVERITY_INFO) -> None:
        """STATUSTEXT; texts over 50 bytes go in chunks sharing an id (MAVLink 2 rule: the
        last chunk is shorter than 50 bytes, empty if need be)."""
        self.log.append(text)
        raw = text.encode()
        if len(raw) <= 50:
            self._send(M.MAVLink_statustext_message(severity, raw, 0, 0))
            return
        self._text_id = self._text_id % 65535 + 1
        chunks = [raw[i:i + 50] for i in range(0, len(raw), 50)]
        if len(chunks[-1]) == 50:
            chunks.append(b"")
        for seq, chunk in enumerate(chunks[:256]):
            self._send(M.MAVLink_statustext_message(severity, chunk, self._text_id, seq))

    # --------------------------------------------------------------- handlers
    def _on_heartbeat(self, msg: Any, now: float) -> None:
        if msg.type == M.MAV_TYPE_GCS or msg.get_srcComponent() != self.compid:
            if not self.gcs_connected:
                self.log.append(f"ground station {msg.get_srcSystem()}/"
                                f"{msg.get_srcComponent()} connected")
            self.last_gcs_heartbeat = now
            self.gcs_connected = True
            self.vehicle.gcs_heard(now)

    def _param_value(self, index: int) -> Any:
        p = TABLE[index]
        return M.MAVLink_param_value_message(p.name.encode(), self.vehicle.params[p.name],
                                             M.MAV_PARAM_TYPE_REAL32, len(TABLE), index)

    def _on_param_request_list(self, msg: Any, now: float) -> None:
        # streamed by telemetry() to this station, not at once
        self._param_queues[self._station] = list(range(len(TABLE)))

    def _on_param_request_read(self, msg: Any, now: float) -> None:
        index = msg.param_index
        if index == -1:  # only -1 means "by name" (MAVLink PARAM_REQUEST_READ)
            name = param_id(msg.param_id)
            if name not in BY_NAME:
                self.statustext(f"unknown parameter {name}", M.MAV_SEVERITY_WARNING)
                return
            index = next(i for i, p in enumerate(TABLE) if p.name == name)
        if not 0 <= index < len(TABLE):
            self.statustext(f"parameter index {index} out of range", M.MAV_SEVERITY_WARNING)
            return
        self._send(self._param_value(index))

    def _on_param_set(self, msg: Any, now: float) -> None:
        name = param_id(msg.param_id)
        if name not in BY_NAME:
            self.statustext(f"param set refused: unknown parameter {name}",
                            M.MAV_SEVERITY_WARNING)
            return
        index = next(i for i, p in enumerate(TABLE) if p.name == name)
        try:
            old = self.vehicle.params[name]
            new = self.vehicle.params.set(name, float(msg.param_value))
            if new != old:
                text = f"param {name} {old:g} -> {new:g}"  # an event: everyone's
                self._send_to_all(lambda: self.statustext(text))
        except ParamError as e:
            self.statustext(f"param set refused: {e}", M.MAV_SEVERITY_WARNING)  # to the setter
        # the value now in force (unchanged if refused), to every station
        self._send_to_all(lambda: self._send(self._param_value(index)))

    def _ack(self, msg: Any, result: int) -> None:
        self.counters.commands += 1
        if result == M.MAV_RESULT_ACCEPTED:
            self.counters.commands_accepted += 1
        else:
            self.counters.commands_refused += 1
        self._send(M.MAVLink_command_ack_message(
            msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))

    def _height(self, msg: Any, h_m: float, what: str, frame: int = M.MAV_FRAME_GLOBAL) -> int:
        if frame not in ALTITUDE_FRAMES:
            name = M.enums["MAV_FRAME"][frame].name if frame in M.enums["MAV_FRAME"] else frame
            self.statustext(f"{what} refused: frame {name} unsupported; altitudes are global "
                            "(GLOBAL, GLOBAL_RELATIVE_ALT, GLOBAL_TERRAIN_ALT, ..._INT)",
                            M.MAV_SEVERITY_WARNING)
            return int(M.MAV_RESULT_DENIED)
        try:
            self.vehicle.command_height(h_m)
        except CommandRefused as e:
            self.statustext(f"{what} refused: {e}", M.MAV_SEVERITY_WARNING)
            return int(M.MAV_RESULT_DENIED)
        return int(M.MAV_RESULT_ACCEPTED)

    def _on_command(self, msg: Any, now: float) -> None:
        c = msg.command
        is_int = msg.get_msgId() == M.MAVLINK_MSG_ID_COMMAND_INT
        if c == M.MAV_CMD_DO_CHANGE_ALTITUDE:
            self._ack(msg, self._height(msg, float(msg.param1), "DO_CHANGE_ALTITUDE",
                                        _frame(msg.param2)))
        elif c == M.MAV_CMD_DO_REPOSITION:
            alt = float(msg.z) if is_int else float(msg.param7)
            frame = int(msg.frame) if is_int else M.MAV_FRAME_GLOBAL  # COMMAND_LONG: global
            self._ack(msg, self._height(msg, alt, "DO_REPOSITION", frame))
        elif c == M.MAV_CMD_DO_SET_MODE:
            self._ack(msg, self._set_mode(int(msg.param1), int(msg.param2), int(msg.param3)))
        elif c in (M.MAV_CMD_REQUEST_MESSAGE, M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES):
            msg_id = (int(msg.param1) if c == M.MAV_CMD_REQUEST_MESSAGE
                      else M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
            reply = self._one_off(msg_id)
            self._ack(msg, M.MAV_RESULT_ACCEPTED if reply is not None else M.MAV_RESULT_DENIED)
            if reply is not None:
                self._send(reply)
        elif c in (M.MAV_CMD_REQUEST_PROTOCOL_VERSION, M.MAV_CMD_GET_HOME_POSITION):
            # both deprecated forms of REQUEST_MESSAGE, still sent by ground stations
            self._ack(msg, M.MAV_RESULT_ACCEPTED)
            self._send(self._one_off(PROTOCOL_VERSION_ID if c == M.MAV_CMD_REQUEST_PROTOCOL_VERSION
                                     else M.MAVLINK_MSG_ID_HOME_POSITION))
        elif c == M.MAV_CMD_DO_SET_MISSION_CURRENT:
            m = self.vehicle.mission
            ok = m is not None and 0 <= int(msg.param1) < len(m.items)
            if ok and m is not None:
                m.set_current(int(msg.param1))
            self._ack(msg, M.MAV_RESULT_ACCEPTED if ok else M.MAV_RESULT_DENIED)
        elif c == M.MAV_CMD_SET_MESSAGE_INTERVAL:
            self._ack(msg, self._set_interval(int(msg.param1), float(msg.param2)))
        elif c == M.MAV_CMD_COMPONENT_ARM_DISARM:
            # always armed in flight: arming is accepted, disarming mid-air is refused
            self._ack(msg, M.MAV_RESULT_ACCEPTED if msg.param1 == 1 else M.MAV_RESULT_DENIED)
        else:
            self._ack(msg, M.MAV_RESULT_UNSUPPORTED)

    def _set_interval(self, msg_id: int, interval_us: float) -> int:
        """For the station that asked only (issue 13 item 6)."""
        ok = self.rates.set(self._station, msg_id, interval_us)
        return int(M.MAV_RESULT_ACCEPTED if ok else M.MAV_RESULT_DENIED)

    def _set_mode(self, base_mode: int, custom_mode: int, custom_sub_mode: int = 0) -> int:
        name = modes.requested_mode(custom_mode, custom_sub_mode)
        if name is None:
            numbers = ", ".join(f"{k}={v}" for k, v in modes.MODES.items())
            self.statustext(f"mode {custom_mode} unsupported (PX4 AUTO.MISSION / AUTO.LOITER, "
                            f"or {numbers})", M.MAV_SEVERITY_WARNING)
            return int(M.MAV_RESULT_DENIED)
        self.vehicle.set_mode(name)
        return int(M.MAV_RESULT_ACCEPTED)

    def _on_set_mode_msg(self, msg: Any, now: float) -> None:
        self._set_mode(msg.base_mode, msg.custom_mode)

    def _on_position_target(self, msg: Any, now: float) -> None:
        if msg.type_mask & M.POSITION_TARGET_TYPEMASK_Z_IGNORE:
            return
        self._height(msg, float(msg.alt), "SET_POSITION_TARGET_GLOBAL_INT",
                     int(msg.coordinate_frame))

    def _on_mission_item(self, msg: Any, now: float) -> None:
        mission_type = getattr(msg, "mission_type", 0)
        if msg.current in (2, 3):  # guided goto (2) / change altitude (3)
            result = self._height(msg, float(msg.z), "MISSION_ITEM", int(msg.frame))
            code = (M.MAV_MISSION_ACCEPTED if result == M.MAV_RESULT_ACCEPTED
                    else M.MAV_MISSION_DENIED)
        else:  # an item of a mission upload
            self.missions.on_item(msg, now)
            return
        self._send(M.MAVLink_mission_ack_message(msg.get_srcSystem(), msg.get_srcComponent(),
                                                 code, mission_type))

    def _install_mission(self, items: list[Item]) -> None:
        """An upload completed (or a clear): AUTO flies it from its first item."""
        self.vehicle.mission = MissionRunner(items) if items else None
        self.log.append(f"mission: {len(items)} items" if items else "mission cleared")

    def _on_mission_set_current(self, msg: Any, now: float) -> None:
        m = self.vehicle.mission
        if m is not None and 0 <= msg.seq < len(m.items):
            m.set_current(msg.seq)
        self._send(mission_current(m, self.vehicle.mode == "AUTO"))

    def _on_timesync(self, msg: Any, now: float) -> None:
        """Answer a TIMESYNC request (tc1 = 0): tc1 = our wall-clock time (ns), ts1 mirrored.
        A response (tc1 != 0) is someone else's answer and is ignored."""
        if msg.tc1 == 0:
            self._send(M.MAVLink_timesync_message(int(now * 1e9), msg.ts1))

    def _on_ftp(self, msg: Any, now: float) -> None:
        """Refuse every MAVFTP request at once (NAK, FileNotFound) so clients fall back to the
        parameter protocol."""
        req = bytes(msg.payload)
        seq = struct.unpack_from("<H", req, 0)[0] if len(req) >= 2 else 0
        session = req[2] if len(req) > 2 else 0
        opcode = req[3] if len(req) > 3 else 0
        nak = bytearray(251)
        struct.pack_into("<HBBBBB", nak, 0, (seq + 1) & 0xFFFF, session, 129, 1, opcode, 0)
        nak[12] = 10  # MAVFTP error FileNotFound
        self._send(M.MAVLink_file_transfer_protocol_message(
            0, msg.get_srcSystem(), msg.get_srcComponent(), list(nak)))

    # -------------------------------------------------------------- telemetry
    def _one_off(self, msg_id: int) -> Any | None:
        if msg_id == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            caps = (M.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                    | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                    | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
                    | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT)
            major, minor, patch = (_version() + [0, 0, 0])[:3]
            sw = (major << 24) | (minor << 16) | (patch << 8) | 0xFF
            return M.MAVLink_autopilot_version_message(caps, sw, 0, 0, 0, [0] * 8, [0] * 8,
                                                       [0] * 8, 0, 0, self.sysid, [0] * 18)
        if msg_id == PROTOCOL_VERSION_ID:
            return protocol_version()
        if msg_id in DEFAULT_RATES_HZ or msg_id == M.MAVLINK_MSG_ID_PARAM_VALUE:
            return self._build(msg_id)
        return None

    def telemetry(self, now: float) -> list[bytes]:
        """The frames of :meth:`routed_telemetry` without their routes (one station)."""
        return [f for r in self.routed_telemetry(now) for f in r.frames]

    def routed_telemetry(self, now: float) -> list[Routed]:
        """Frames due at wall time ``now`` and where they go: streams (broadcast, or one
        station's own rate), parameter streams and mission retries to the station that asked,
        new events to everyone."""
        out: list[Routed] = []

        def route(to: Station | None = None, exclude: frozenset[Station] = frozenset()
                  ) -> None:
            frames = self._take()
            if frames:
                out.append(Routed(tuple(frames), to, exclude))

        # Items reached go out before this call's streams: a MISSION_CURRENT saying COMPLETE
        # must not reach a station ahead of the MISSION_ITEM_REACHED of the last items.
        while self.vehicle.mission is not None and self.vehicle.mission.reached:
            self._send(M.MAVLink_mission_item_reached_message(
                self.vehicle.mission.reached.pop(0)))
        self._broadcast += self._take()
        if self._broadcast:
            out.append(Routed(tuple(self._broadcast)))
            self._broadcast = []
        out += self._take_others()  # those of on_datagram not yet taken
        if self.gcs_connected and self.last_gcs_heartbeat is not None and \
                now - self.last_gcs_heartbeat > self._heartbeat_timeout_s:
            self.gcs_connected = False
            self.log.append("ground station link lost (no heartbeat)")
        self.vehicle.gcs_check(now)  # the GCS failsafe (FS_LONG_ACTN, FS_LONG_TIMEOUT)
        for msg_id, station, exclude in self.rates.due(now):
            try:
                built = self._build(msg_id)
                if built is not None:
                    for m in built if isinstance(built, list) else [built]:
                        self._send(m)
            except Exception as e:  # noqa: BLE001 - a value that cannot be packed
                self._take()
                self.counters.telemetry_errors += 1
                self.counters.drop(f"telemetry {type(e).__name__}"[:40])
            route(station, exclude)
        route(self.missions.tick(now))  # retries to the uploading station, whoever spoke last
        for station, queue in list(self._param_queues.items()):
            for _ in range(min(len(queue), 10)):
                self._send(self._param_value(queue.pop(0)))
            if not queue:
                del self._param_queues[station]
            route(station)
        events = self.vehicle.events
        while self._events_sent < len(events):
            event = events[self._events_sent]
            self.statustext(event.text, event.severity)
            self._events_sent += 1
        route()
        return _merged(out)

    def next_due(self) -> float:
        return self.rates.next_due()

    def _build(self, msg_id: int) -> Any:
        return telemetry_message(self.vehicle, msg_id)


ALTITUDE_FRAMES = frozenset((
    M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT,
    M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT))
"""Frames an altitude command may use. Home and the mean sea surface are at 0 m MSL, so in
each the altitude is the height above the mean surface to hold (docs/protocol.md); a local or
body frame (z down, offsets) would mean something else and is refused."""


def _merged(routes: list[Routed]) -> list[Routed]:
    """One Routed per destination (fewer datagrams), in the order each first appears."""
    by_dest: dict[tuple[Station | None, frozenset[Station]], list[bytes]] = {}
    for r in routes:
        by_dest.setdefault((r.to, r.exclude), []).extend(r.frames)
    return [Routed(tuple(frames), to, ex) for (to, ex), frames in by_dest.items()]


def _frame(param: float) -> int:
    """A frame sent in a float parameter (DO_CHANGE_ALTITUDE param2); -1 if not a whole number."""
    return int(param) if math.isfinite(param) and param == int(param) else -1


def _version() -> list[int]:
    try:
        return [int(x) for x in metadata.version("seaskim").split(".")[:3]]
    except (metadata.PackageNotFoundError, ValueError):
        return [0, 0, 0]
