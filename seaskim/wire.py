"""The plant <-> autopilot wire contract (docs/protocol.md, "plant link").

Standard common-dialect MAVLink 2 messages only:

plant -> autopilot, one datagram per frame:
  ODOMETRY (331)            time_usec = frame stamp (simulation time, us); the radar-relative
                            kinematics: z = -h (m, height above the local surface, NaN on a
                            dropout), vz = -hdot (m/s); q = attitude (pitch theta); pitchspeed = q;
                            reset_counter = simulation session (a new value = a new simulation);
                            frame_id = child_frame_id = MAV_FRAME_LOCAL_FRD,
                            estimator_type = MAV_ESTIMATOR_TYPE_LIDAR (range sensor), quality 100/0
  LOCAL_POSITION_NED (32)   inertial x (along track, m), z = -h_cal (m), vx, vz (m/s): V, gamma
autopilot -> plant:
  HIL_ACTUATOR_CONTROLS (93) time_usec = the stamp it answers; controls[0] = T / 800 N,
                            controls[1] = delta_e / 30 deg; flags = LOCKSTEP

Every control-path value is a float32 field. :func:`sensor_values` and :func:`actuator_values`
(compiled, called by :func:`sensor_wire` / :func:`actuator_wire` and by the whole-flight
runner) apply exactly the rounding the bytes apply, so the in-process runner (which skips the bytes)
and the two-process SITL see identical numbers. The codec below is sockets-free: bytes in,
values out (h11 style). It is hand-written on the metadata of pymavlink's generated classes
(ids, CRC extras, wire formats: nothing copied) because pymavlink's pack/decode costs ~25 us
a message, most of the lockstep budget (benchmarks/codec.py).
"""

from __future__ import annotations

import hashlib
import math
import struct
import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from fastcrc import crc16
from numba import njit
from pymavlink.dialects.v20 import common as mavlink

THRUST_FULL_SCALE_N = 800.0
"""controls[0] = 1.0 means this thrust (paper Table 2 upper bound)."""
ELEVATOR_FULL_SCALE_RAD = math.radians(30.0)
"""controls[1] = +-1.0 means this elevator deflection (paper Table 2)."""



def f32(x: float) -> float:
    """Round a float to the nearest float32 (what a MAVLink float field carries)."""
    return float(struct.unpack("<f", struct.pack("<f", x))[0])


class SensorWire(NamedTuple):
    """Plant -> autopilot values exactly as they cross the wire (float32-rounded)."""

    time_usec: int
    radar_z_m: float  # -h
    radar_vz_m_s: float  # -hdot
    q_w: float
    q_y: float
    pitchspeed_rad_s: float
    x_m: float
    z_m: float  # -h_cal
    vx_m_s: float
    vz_m_s: float  # -V sin(gamma)
    session: int = 0  # ODOMETRY.reset_counter: changes when a new simulation starts


class DecodedSensors(NamedTuple):
    """What the autopilot recovers from a SensorWire (SI)."""

    t_s: float
    h_m: float
    hdot_m_s: float
    v_m_s: float
    gamma_rad: float
    theta_rad: float
    q_rad_s: float
    x_m: float
    h_cal_m: float


def frame_period_us(rate_hz: float) -> int:
    """The lockstep frame period in whole microseconds (frames are stamped ``k * period`` in
    ``time_usec``); ValueError for a rate whose period is not a whole number of them."""
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"frame rate must be finite and > 0 Hz, got {rate_hz!r}")
    period_us = round(1e6 / rate_hz)
    if period_us < 1 or abs(period_us * rate_hz - 1e6) > 1e-6:
        raise ValueError(f"frame rate {rate_hz:g} Hz: the period must be a whole number of "
                         "microseconds")
    return period_us


@njit(cache=True)
def sensor_values(radar_h_m: float, radar_hdot_m_s: float, x_m: float, h_cal_m: float,
                  v_m_s: float, gamma_rad: float, theta_rad: float, q_rad_s: float
                  ) -> tuple[float, float, float, float, float, float, float, float, float]:
    """The nine float32 values of a sensor datagram (the only copy of the plant side of the
    wire's rounding; compiled, so the whole-flight runner calls it too): -h, -hdot, the pitch
    quaternion [cos, 0, sin, 0] of theta / 2, q, x, -h_cal, vx = V cos(gamma),
    vz = -V sin(gamma). A value beyond float32's range becomes +-inf (the receiver's range
    check refuses it)."""
    half = 0.5 * theta_rad
    f = np.float32
    return (float(f(-radar_h_m)), float(f(-radar_hdot_m_s)), float(f(math.cos(half))),
            float(f(math.sin(half))), float(f(q_rad_s)), float(f(x_m)), float(f(-h_cal_m)),
            float(f(v_m_s * math.cos(gamma_rad))), float(f(-v_m_s * math.sin(gamma_rad))))


@njit(cache=True)
def decoded_values(time_usec: int, radar_z_m: float, radar_vz_m_s: float, q_w: float,
                   q_y: float, pitchspeed_rad_s: float, x_m: float, z_m: float, vx_m_s: float,
                   vz_m_s: float
                   ) -> tuple[float, float, float, float, float, float, float, float, float]:
    """The autopilot side, once: wire values -> SI (t, h, hdot, V, gamma, theta, q, x, h_cal):
    theta from the quaternion, V and gamma from the velocity."""
    return (time_usec * 1e-6, -radar_z_m, -radar_vz_m_s, math.hypot(vx_m_s, vz_m_s),
            math.atan2(-vz_m_s, vx_m_s), 2.0 * math.atan2(q_y, q_w), pitchspeed_rad_s, x_m,
            -z_m)


@njit(cache=True)
def actuator_values(thrust_n: float, elevator_rad: float) -> tuple[float, float]:
    """The two float32 controls of an actuator reply (T / 800 N, delta_e / 30 deg)."""
    return (float(np.float32(thrust_n / THRUST_FULL_SCALE_N)),
            float(np.float32(elevator_rad / ELEVATOR_FULL_SCALE_RAD)))


@njit(cache=True)
def applied_values(throttle: float, elevator: float) -> tuple[float, float]:
    """The plant side of an actuator reply: wire controls -> (thrust_n, elevator_rad)."""
    return throttle * THRUST_FULL_SCALE_N, elevator * ELEVATOR_FULL_SCALE_RAD


def sensor_wire(time_usec: int, radar_h_m: float, radar_hdot_m_s: float, x_m: float,
                h_cal_m: float, v_m_s: float, gamma_rad: float, theta_rad: float,
                q_rad_s: float) -> SensorWire:
    """Plant side: SI measurement -> wire values (:func:`sensor_values`)."""
    return SensorWire(time_usec, *sensor_values(radar_h_m, radar_hdot_m_s, x_m, h_cal_m,
                                                v_m_s, gamma_rad, theta_rad, q_rad_s))


def decode_sensors(w: SensorWire) -> DecodedSensors:
    """Autopilot side: wire values -> SI (:func:`decoded_values`)."""
    return DecodedSensors(*decoded_values(w.time_usec, w.radar_z_m, w.radar_vz_m_s, w.q_w,
                                          w.q_y, w.pitchspeed_rad_s, w.x_m, w.z_m, w.vx_m_s,
                                          w.vz_m_s))


class ActuatorWire(NamedTuple):
    time_usec: int
    throttle: float  # float32, T / THRUST_FULL_SCALE_N
    elevator: float  # float32, delta_e / ELEVATOR_FULL_SCALE_RAD


def actuator_wire(time_usec: int, thrust_n: float, elevator_rad: float) -> ActuatorWire:
    """Autopilot side: SI command -> wire values (:func:`actuator_values`)."""
    return ActuatorWire(time_usec, *actuator_values(thrust_n, elevator_rad))


def decode_actuators(w: ActuatorWire) -> tuple[float, float]:
    """Plant side: wire values -> (thrust_n, elevator_rad) (:func:`applied_values`)."""
    return applied_values(w.throttle, w.elevator)


# ------------------------------------------------------------------------------------------
# MAVLink 2 framing for the three plant-link messages.

_STX = 0xFD
_HEADER = struct.Struct("<BBBBBBBHB")  # stx len incompat compat seq sys comp msgid(lo16, hi8)


def _crc(header_and_payload: bytes, crc_extra: int) -> int:
    return int(crc16.mcrf4xx(header_and_payload[1:] + bytes((crc_extra,)), 0xFFFF))


def frame(msg_id: int, crc_extra: int, payload: bytes, seq: int, sysid: int, compid: int,
          signed_tail: bytes | None = None, signing: LinkSigning | None = None) -> bytes:
    """A MAVLink 2 frame around ``payload``; trailing zero bytes are truncated. With
    ``signing`` and ``signed_tail`` (link id + timestamp, :meth:`LinkSigning.next_tail`) the
    frame is signed (incompat flag 0x01, 13 more bytes)."""
    n = len(payload)
    while n > 1 and payload[n - 1] == 0:
        n -= 1
    signed = signing is not None and signed_tail is not None
    head = _HEADER.pack(_STX, n, 1 if signed else 0, 0, seq & 0xFF, sysid, compid,
                        msg_id & 0xFFFF, msg_id >> 16)
    body = head + payload[:n]
    body += struct.pack("<H", _crc(body, crc_extra))
    if signing is not None and signed_tail is not None:
        return signing.sign(body, signed_tail)
    return body


SIGNING_EPOCH_S = 1420070400
"""MAVLink signing timestamps count 10 us units since 2015-01-01 00:00 UTC."""


def signing_timestamp_now() -> int:
    """The MAVLink signing time now (10 us units since 2015-01-01)."""
    return int((time.time() - SIGNING_EPOCH_S) * 100_000)


class LinkSigning:
    """MAVLink 2 message signing for the plant link (docs/protocol.md, "Signing").

    Sender: :meth:`next_tail` gives the link id and a timestamp that grows by one per
    datagram; every frame of one datagram carries the same tail, so a retransmission is the
    same bytes. Receiver: :meth:`check` verifies the 48-bit SHA-256 signature and that the
    timestamp never decreases per stream (link id, system, component). Equal is accepted: it
    can only be a copy of the newest datagram, which the lockstep rules answer as a
    duplicate. A stream's timestamp is recorded only once the signature checks out, so a
    forged far-future timestamp cannot block the genuine stream.
    """

    def __init__(self, key: bytes, link_id: int = 0, timestamp: int | None = None) -> None:
        if len(key) != 32:
            raise ValueError(f"a signing key has 32 bytes, got {len(key)}")
        self.link_id = link_id & 0xFF
        self.timestamp = signing_timestamp_now() if timestamp is None else timestamp
        self._keyed = hashlib.sha256(key)
        self._streams: dict[tuple[int, int, int], int] = {}

    def next_tail(self) -> bytes:
        """Link id + 48-bit timestamp (7 bytes) for the next datagram."""
        self.timestamp += 1
        return _SIG_TAIL.pack(self.link_id, self.timestamp & 0xFFFFFFFF,
                              (self.timestamp >> 32) & 0xFFFF)

    def sign(self, body: bytes, tail: bytes) -> bytes:
        """``body`` (an incompat-0x01 frame through its CRC) + tail + signature."""
        h = self._keyed.copy()
        h.update(body)
        h.update(tail)
        return body + tail + h.digest()[:6]

    def check(self, whole: bytes, sysid: int, compid: int) -> str | None:
        """None if the signed frame ``whole`` is genuine and not a replay, else the reason
        (``bad_signature`` or ``replay``)."""
        h = self._keyed.copy()
        h.update(whole[:-6])
        if h.digest()[:6] != whole[-6:]:
            return "bad_signature"
        link_id, lo, hi = _SIG_TAIL.unpack_from(whole, len(whole) - 13)
        ts = lo | (hi << 32)
        key = (link_id, sysid, compid)
        if ts < self._streams.get(key, -1):
            return "replay"
        self._streams[key] = ts
        return None


_SIG_TAIL = struct.Struct("<BIH")


_ODOM = mavlink.MAVLink_odometry_message
_LPOS = mavlink.MAVLink_local_position_ned_message
_HACT = mavlink.MAVLink_hil_actuator_controls_message
_ODOM_S = struct.Struct(_ODOM.unpacker.format)
_ODOM_RESET_COUNTER = 1 + 3 + 4 + 3 + 3 + 21 + 21 + 2  # flat index of reset_counter (58)
_LPOS_S = struct.Struct(_LPOS.unpacker.format)
_HACT_S = struct.Struct(_HACT.unpacker.format)
_NAN21 = (math.nan,) + (0.0,) * 20
_LOCAL_FRD = mavlink.MAV_FRAME_LOCAL_FRD
_LIDAR = mavlink.MAV_ESTIMATOR_TYPE_LIDAR
_LOCKSTEP = mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
_MODE_HIL = mavlink.MAV_MODE_FLAG_HIL_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED


# ODOMETRY wire order: time_usec, x, y, z, q[4], vx, vy, vz, rates[3], cov[21], cov[21],
# frame_id, child_frame_id, reset_counter, estimator_type, quality. The covariances never
# change, so the payload is packed as head + constant middle + tail (checked against the
# full format in tests/test_wire.py).
_ODOM_HEAD = struct.Struct("<Q13f")
_ODOM_COV = struct.pack("<42f", *_NAN21, *_NAN21)
_ODOM_TAIL = struct.Struct("<BBBBb")
assert _ODOM_HEAD.size + len(_ODOM_COV) + _ODOM_TAIL.size == _ODOM_S.size


def encode_sensors(w: SensorWire, seq: int, sysid: int, compid: int,
                   signing: LinkSigning | None = None) -> bytes:
    """Plant side: one datagram (ODOMETRY + LOCAL_POSITION_NED) for a frame (signed when
    ``signing`` is given)."""
    valid = math.isfinite(w.radar_z_m)
    odom = (_ODOM_HEAD.pack(w.time_usec, w.x_m, 0.0, w.radar_z_m, w.q_w, 0.0, w.q_y, 0.0,
                            w.vx_m_s, 0.0, w.radar_vz_m_s, 0.0, w.pitchspeed_rad_s, 0.0)
            + _ODOM_COV + _ODOM_TAIL.pack(_LOCAL_FRD, _LOCAL_FRD, w.session & 0xFF, _LIDAR,
                                          100 if valid else 0))
    lpos = _LPOS_S.pack((w.time_usec // 1000) & 0xFFFFFFFF, w.x_m, 0.0, w.z_m, w.vx_m_s, 0.0,
                        w.vz_m_s)
    tail = signing.next_tail() if signing is not None else None
    return (frame(_ODOM.id, _ODOM.crc_extra, odom, seq, sysid, compid, tail, signing)
            + frame(_LPOS.id, _LPOS.crc_extra, lpos, seq + 1, sysid, compid, tail, signing))


def encode_actuators(w: ActuatorWire, seq: int, sysid: int, compid: int,
                     signing: LinkSigning | None = None) -> bytes:
    """Autopilot side: one HIL_ACTUATOR_CONTROLS datagram (signed when ``signing`` is given)."""
    controls = (w.throttle, w.elevator) + (0.0,) * 14
    payload = _HACT_S.pack(w.time_usec, _LOCKSTEP, *controls, _MODE_HIL)
    tail = signing.next_tail() if signing is not None else None
    return frame(_HACT.id, _HACT.crc_extra, payload, seq, sysid, compid, tail, signing)


@dataclass
class LinkCounters:
    """What a decoder dropped, by reason (all counted, none raised)."""

    frames_ok: int = 0
    bad_crc: int = 0
    malformed: int = 0
    unknown_msg: int = 0
    wrong_system: int = 0
    empty: int = 0  # datagrams with no bytes at all
    out_of_range: int = 0  # well-formed, but a value outside its physical range (RANGES)
    unsigned: int = 0  # signing on: an unsigned frame
    bad_signature: int = 0  # signing on: signed with another key, or altered
    replay: int = 0  # signing on: a timestamp older than its stream's newest
    by_reason: dict[str, int] = field(default_factory=dict)

    @property
    def dropped(self) -> int:
        return (self.bad_crc + self.malformed + self.unknown_msg + self.wrong_system
                + self.empty + self.out_of_range + self.unsigned + self.bad_signature
                + self.replay)


_KNOWN = {m.id: m for m in (_ODOM, _LPOS, _HACT)}


def iter_frames(data: bytes, counters: LinkCounters, accept_sysid: int | None,
                signing: LinkSigning | None = None) -> list[tuple[int, bytes]]:
    """Split a datagram into (msg_id, payload) of valid frames; count everything dropped.

    Payloads are zero-extended to the message's full length (MAVLink 2 truncation).
    Garbage before or between frames is skipped up to the next start byte. With ``signing``
    only frames signed with its key (and not replayed) pass.
    """
    out: list[tuple[int, bytes]] = []
    i, n = 0, len(data)
    if n == 0:
        counters.empty += 1
        return out
    while i < n:
        if data[i] != _STX:
            j = data.find(bytes((_STX,)), i)
            counters.malformed += 1
            if j < 0:
                break
            i = j
        if n - i < 12:
            counters.malformed += 1
            break
        plen, incompat = data[i + 1], data[i + 2]
        total = 12 + plen + (13 if incompat & 1 else 0)
        if n - i < total:
            counters.malformed += 1
            break
        msg_id = data[i + 7] | (data[i + 8] << 8) | (data[i + 9] << 16)
        cls = _KNOWN.get(msg_id)
        if cls is None:
            counters.unknown_msg += 1
            i += total
            continue
        body = data[i:i + 10 + plen]
        crc = data[i + 10 + plen] | (data[i + 11 + plen] << 8)
        if crc != _crc(body, cls.crc_extra):
            counters.bad_crc += 1
            i += 1  # resynchronise on the next start byte
            continue
        if signing is not None:
            if not incompat & 1:
                counters.unsigned += 1
                i += total
                continue
            why = signing.check(data[i:i + total], data[i + 5], data[i + 6])
            if why is not None:
                if why == "replay":
                    counters.replay += 1
                else:
                    counters.bad_signature += 1
                i += total
                continue
        if accept_sysid is not None and data[i + 5] != accept_sysid:
            counters.wrong_system += 1
            i += total
            continue
        full = cls.unpacker.size
        payload = body[10:]
        if len(payload) > full:
            counters.malformed += 1
            i += total
            continue
        out.append((msg_id, payload + bytes(full - len(payload))))
        counters.frames_ok += 1
        i += total
    return out


# Physical ranges of the plant-link values (docs/protocol.md, "Validation"). A value outside
# them (or NaN/inf where none is allowed) makes the datagram bad: counted out_of_range,
# never decoded. The bounds are far outside any flight (the plant stops at V > 500 m/s) and
# small enough that every telemetry field (int32 mm/cm, degE7, float32) can carry them.
MAX_STAMP_US = 1 << 40
"""Largest frame stamp accepted (~12.7 days of simulated time)."""
MAX_ABS_POSITION_M = 5.0e6
"""|x| (along track, m): 5000 km, so the telemetry latitude stays a latitude."""
MAX_ABS_HEIGHT_M = 1.0e5
"""|h|, |h_cal| (m)."""
MAX_ABS_SPEED_M_S = 1.0e4
"""|vx|, |vz|, |hdot| (m/s)."""
MAX_ABS_RATE_RAD_S = 1.0e2
"""|q| pitch rate (rad/s)."""
MAX_ABS_CONTROL = 1.0e3
"""|controls[0]|, |controls[1]| (normalised; the plant clips to its limits)."""


def sensors_in_range(w: SensorWire) -> bool:
    """True if every value of ``w`` is finite and inside its physical range; the radar
    values (z, vz) may also be NaN (no return: a dropout), never inf."""
    if not (0 <= w.time_usec <= MAX_STAMP_US):
        return False
    rz, rvz = w.radar_z_m, w.radar_vz_m_s
    if rz == rz and not -MAX_ABS_HEIGHT_M <= rz <= MAX_ABS_HEIGHT_M:  # NaN != NaN: a dropout
        return False
    if rvz == rvz and not -MAX_ABS_SPEED_M_S <= rvz <= MAX_ABS_SPEED_M_S:
        return False
    return (-1.0 <= w.q_w <= 1.0 and -1.0 <= w.q_y <= 1.0
            and -MAX_ABS_RATE_RAD_S <= w.pitchspeed_rad_s <= MAX_ABS_RATE_RAD_S
            and -MAX_ABS_POSITION_M <= w.x_m <= MAX_ABS_POSITION_M
            and -MAX_ABS_HEIGHT_M <= w.z_m <= MAX_ABS_HEIGHT_M
            and -MAX_ABS_SPEED_M_S <= w.vx_m_s <= MAX_ABS_SPEED_M_S
            and -MAX_ABS_SPEED_M_S <= w.vz_m_s <= MAX_ABS_SPEED_M_S
            and (w.q_w != 0.0 or w.q_y != 0.0))  # comparisons are False for NaN


def decode_sensor_datagram(data: bytes, counters: LinkCounters,
                           accept_sysid: int | None = None,
                           signing: LinkSigning | None = None) -> SensorWire | None:
    """Autopilot side: a datagram -> SensorWire, or None unless both messages of one stamp
    arrived intact with every value in range (:func:`sensors_in_range`)."""
    odom = lpos = None
    for msg_id, payload in iter_frames(data, counters, accept_sysid, signing):
        if msg_id == _ODOM.id:
            odom = _ODOM_S.unpack(payload)
        elif msg_id == _LPOS.id:
            lpos = _LPOS_S.unpack(payload)
    if odom is None or lpos is None or (odom[0] // 1000) & 0xFFFFFFFF != lpos[0]:
        return None
    # odom is flat: time, x y z, q[4], vx vy vz, rates[3], covariances[21 + 21], frame ids, ...
    w = SensorWire(odom[0], odom[3], odom[10], odom[4], odom[6], odom[12], odom[1], lpos[3],
                   odom[8], lpos[6], odom[_ODOM_RESET_COUNTER])
    if not sensors_in_range(w):
        counters.out_of_range += 1
        return None
    return w


def decode_actuator_datagram(data: bytes, counters: LinkCounters,
                             accept_sysid: int | None = None,
                             signing: LinkSigning | None = None) -> ActuatorWire | None:
    """Plant side: a datagram -> the last HIL_ACTUATOR_CONTROLS in it whose controls are
    finite and within MAX_ABS_CONTROL, or None."""
    result = None
    for msg_id, payload in iter_frames(data, counters, accept_sysid, signing):
        if msg_id == _HACT.id:
            v = _HACT_S.unpack(payload)
            if (v[0] <= MAX_STAMP_US and -MAX_ABS_CONTROL <= v[2] <= MAX_ABS_CONTROL
                    and -MAX_ABS_CONTROL <= v[3] <= MAX_ABS_CONTROL):
                result = ActuatorWire(v[0], v[2], v[3])
            else:
                counters.out_of_range += 1
    return result
