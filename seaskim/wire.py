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

import math
import struct
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray
from pymavlink.dialects.v20 import common as mavlink

import seaskim._kernels
from seaskim import _codec
from seaskim._jit import cache_depends_on
from seaskim._kernels import hypot

cache_depends_on(__file__, seaskim._kernels.__file__)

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
    f, d = np.float32, np.float64  # d(f(x)): a float64 (numba's float() keeps float32)
    return (d(f(-radar_h_m)), d(f(-radar_hdot_m_s)), d(f(math.cos(half))),
            d(f(math.sin(half))), d(f(q_rad_s)), d(f(x_m)), d(f(-h_cal_m)),
            d(f(v_m_s * math.cos(gamma_rad))), d(f(-v_m_s * math.sin(gamma_rad))))


@njit(cache=True)
def decoded_values(time_usec: int, radar_z_m: float, radar_vz_m_s: float, q_w: float,
                   q_y: float, pitchspeed_rad_s: float, x_m: float, z_m: float, vx_m_s: float,
                   vz_m_s: float
                   ) -> tuple[float, float, float, float, float, float, float, float, float]:
    """The autopilot side, once: wire values -> SI (t, h, hdot, V, gamma, theta, q, x, h_cal):
    theta from the quaternion, V and gamma from the velocity (V by CPython's hypot algorithm,
    ``seaskim._kernels.hypot``, the bits of the Python decoder this replaced)."""
    return (time_usec * 1e-6, -radar_z_m, -radar_vz_m_s, hypot(vx_m_s, vz_m_s),
            math.atan2(-vz_m_s, vx_m_s), 2.0 * math.atan2(q_y, q_w), pitchspeed_rad_s, x_m,
            -z_m)


@njit(cache=True)
def actuator_values(thrust_n: float, elevator_rad: float) -> tuple[float, float]:
    """The two float32 controls of an actuator reply (T / 800 N, delta_e / 30 deg)."""
    return (np.float64(np.float32(thrust_n / THRUST_FULL_SCALE_N)),
            np.float64(np.float32(elevator_rad / ELEVATOR_FULL_SCALE_RAD)))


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

def frame(msg_id: int, crc_extra: int, payload: bytes, seq: int, sysid: int, compid: int,
          signed_tail: bytes | None = None, signing: LinkSigning | None = None) -> bytes:
    """A MAVLink 2 frame around ``payload``; trailing zero bytes are truncated. With
    ``signing`` and ``signed_tail`` (link id + timestamp, :meth:`LinkSigning.next_tail`) the
    frame is signed (incompat flag 0x01, 13 more bytes)."""
    signed = signing is not None and signed_tail is not None
    body = _codec.frame_bytes(msg_id, crc_extra, np.frombuffer(payload, np.uint8), seq, sysid,
                              compid, signed).tobytes()
    if signing is not None and signed_tail is not None:
        return signing.sign(body, signed_tail)
    return body


SIGNING_EPOCH_S = 1420070400
"""MAVLink signing timestamps count 10 us units since 2015-01-01 00:00 UTC."""


def signing_timestamp_now() -> int:
    """The MAVLink signing time now (10 us units since 2015-01-01)."""
    return int((time.time() - SIGNING_EPOCH_S) * 100_000)


class LinkSigning:
    """MAVLink 2 message signing for the plant link (docs/protocol.md, "Plant-link signing").

    The state is three arrays the compiled codec (``seaskim._codec``) reads and updates, so
    that a signed datagram is encoded or decoded in one compiled call: ``key`` (uint8[32]),
    ``sig`` (int64[2]: link id, timestamp of the last datagram sent) and ``streams``
    (int64[STREAMS_MAX, 4]: rows of link id, system id, component id, newest timestamp;
    link id -1 a free row).

    Sender: each datagram takes the next timestamp (one more than the last); every frame of
    one datagram carries the same tail, so a retransmission is the same bytes. Receiver:
    the 48-bit SHA-256 signature is verified and the timestamp must never decrease per
    stream (link id, system, component). Equal is accepted: it can only be a copy of the
    newest datagram, which the lockstep rules answer as a duplicate. A stream's timestamp
    is recorded only once the signature checks out, so a forged far-future timestamp cannot
    block the genuine stream. The table holds STREAMS_MAX streams; a new stream when it is
    full replaces the one with the smallest timestamp (only a holder of the key can cause
    that; the plant link has one stream each way).
    """

    def __init__(self, key: bytes, link_id: int = 0, timestamp: int | None = None) -> None:
        if len(key) != _codec.KEY_BYTES:
            raise ValueError(f"a signing key has 32 bytes, got {len(key)}")
        self.key: NDArray[np.uint8] = np.frombuffer(bytes(key), np.uint8).copy()
        self.sig: NDArray[np.int64] = np.array(
            [link_id & 0xFF, signing_timestamp_now() if timestamp is None else timestamp],
            np.int64)
        self.streams: NDArray[np.int64] = np.full((_codec.STREAMS_MAX, 4), -1, np.int64)

    @property
    def link_id(self) -> int:
        return int(self.sig[0])

    @link_id.setter
    def link_id(self, value: int) -> None:
        self.sig[0] = value & 0xFF

    @property
    def timestamp(self) -> int:
        """The signing timestamp of the last datagram sent (10 us units since 2015)."""
        return int(self.sig[1])

    @timestamp.setter
    def timestamp(self, value: int) -> None:
        self.sig[1] = value

    def next_tail(self) -> bytes:
        """Link id + 48-bit timestamp (7 bytes) for the next datagram."""
        self.sig[1] += 1
        return _SIG_TAIL.pack(self.link_id, self.timestamp & 0xFFFFFFFF,
                              (self.timestamp >> 32) & 0xFFFF)

    def sign(self, body: bytes, tail: bytes) -> bytes:
        """``body`` (an incompat-0x01 frame through its CRC) + tail + signature
        (``_codec.sign_frame``)."""
        link_id, lo, hi = _SIG_TAIL.unpack(tail)
        buf = np.zeros(len(body) + _codec.SIG_TAIL_BYTES, np.uint8)
        buf[:len(body)] = np.frombuffer(body, np.uint8)
        n = _codec.sign_frame(buf, 0, len(body), self.key, link_id, lo | (hi << 32))
        return buf[:n].tobytes()

    def check(self, whole: bytes, sysid: int, compid: int) -> str | None:
        """None if the signed frame ``whole`` is genuine and not a replay, else the reason
        (``bad_signature`` or ``replay``); ``_codec.check_frame``, whose stream is the
        frame's own (link id, system, component): ``sysid`` and ``compid`` must be its
        header's (ValueError otherwise)."""
        if len(whole) < 12 + _codec.SIG_TAIL_BYTES or (whole[5], whole[6]) != (sysid, compid):
            raise ValueError("check: not a signed frame from (sysid, compid)")
        why = _codec.check_frame(whole, 0, len(whole), self.key, self.streams)
        return (None, "bad_signature", "replay")[why]


_SIG_TAIL = struct.Struct("<BIH")


_ODOM = mavlink.MAVLink_odometry_message
_LPOS = mavlink.MAVLink_local_position_ned_message
_HACT = mavlink.MAVLink_hil_actuator_controls_message
_ODOM_S = struct.Struct(_ODOM.unpacker.format)
_LOCAL_FRD = mavlink.MAV_FRAME_LOCAL_FRD
_LIDAR = mavlink.MAV_ESTIMATOR_TYPE_LIDAR
_LOCKSTEP = mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
_MODE_HIL = mavlink.MAV_MODE_FLAG_HIL_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED
# the compiled codec's byte layouts are these messages' (checked in tests/test_wire.py)
assert (_ODOM.id, _LPOS.id, _HACT.id) == _codec.KINDS


def _stamp_halves(time_usec: int) -> tuple[int, int]:
    """A uint64 stamp as (low, high) 32-bit halves (what the compiled packers take)."""
    if not 0 <= time_usec < 1 << 64:
        raise ValueError(f"time_usec must fit a uint64, got {time_usec}")
    return time_usec & 0xFFFFFFFF, time_usec >> 32


_local = threading.local()


def _out_buffer() -> NDArray[np.uint8]:
    """This thread's datagram buffer for the compiled encoders."""
    buf = getattr(_local, "buf", None)
    if buf is None:
        buf = _local.buf = np.empty(_codec.DATAGRAM_BYTES, np.uint8)
    return buf


def _signing_arrays(signing: LinkSigning | None) -> tuple[
        NDArray[np.uint8], NDArray[np.int64], NDArray[np.int64]]:
    """(key, sig, streams) for the compiled codec (``_codec.NO_*`` when unsigned)."""
    if signing is None:
        return _codec.NO_KEY, _codec.NO_SIG, _codec.NO_STREAMS
    return signing.key, signing.sig, signing.streams


def encode_sensors(w: SensorWire, seq: int, sysid: int, compid: int,
                   signing: LinkSigning | None = None) -> bytes:
    """Plant side: one datagram (ODOMETRY + LOCAL_POSITION_NED) for a frame (signed when
    ``signing`` is given); one compiled call."""
    out = _out_buffer()
    lo, hi = _stamp_halves(w.time_usec)
    key, sig, _ = _signing_arrays(signing)
    n = _codec.sensor_datagram(out, lo, hi, w.radar_z_m, w.radar_vz_m_s, w.q_w, w.q_y,
                               w.pitchspeed_rad_s, w.x_m, w.z_m, w.vx_m_s, w.vz_m_s,
                               w.session, _LOCAL_FRD, _LIDAR, seq, sysid, compid, key, sig)
    return out[:n].tobytes()


def encode_actuators(w: ActuatorWire, seq: int, sysid: int, compid: int,
                     signing: LinkSigning | None = None) -> bytes:
    """Autopilot side: one HIL_ACTUATOR_CONTROLS datagram (signed when ``signing`` is given);
    one compiled call."""
    out = _out_buffer()
    lo, hi = _stamp_halves(w.time_usec)
    key, sig, _ = _signing_arrays(signing)
    n = _codec.actuator_datagram(out, lo, hi, _LOCKSTEP, w.throttle, w.elevator, _MODE_HIL,
                                 seq, sysid, compid, key, sig)
    return out[:n].tobytes()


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


_COUNTER_FIELDS = ("frames_ok", "bad_crc", "malformed", "unknown_msg", "wrong_system",
                   "empty", "unsigned", "bad_signature", "replay")  # _codec's C_* slots


def _add_counts(counters: LinkCounters, values: Sequence[int]) -> None:
    """Add the compiled scanner's counts (C_* order) to ``counters``."""
    counters.frames_ok += values[0]
    if any(values[1:]):
        for name, v in zip(_COUNTER_FIELDS[1:], values[1:], strict=True):
            setattr(counters, name, getattr(counters, name) + v)


def _scan(data: bytes, counters: LinkCounters, accept_sysid: int | None,
          signing: LinkSigning | None) -> tuple[NDArray[np.uint8], NDArray[np.int64]]:
    """The datagram as bytes and its frames that pass (``_codec.scan_frames``, which also
    checks signatures with ``signing``), every drop counted."""
    buf = np.frombuffer(data, np.uint8)
    counts = np.zeros(_codec.N_COUNTS, np.int64)
    key, _, streams = _signing_arrays(signing)
    spans = _codec.scan_frames(buf, -1 if accept_sysid is None else accept_sysid, counts,
                               key, streams)
    _add_counts(counters, counts.tolist())
    return buf, spans


def iter_frames(data: bytes, counters: LinkCounters, accept_sysid: int | None,
                signing: LinkSigning | None = None) -> list[tuple[int, bytes]]:
    """Split a datagram into (msg_id, payload) of valid frames; count everything dropped.

    Payloads are zero-extended to the message's full length (MAVLink 2 truncation).
    Garbage before or between frames is skipped up to the next start byte. With ``signing``
    only frames signed with its key (and not replayed) pass.
    """
    _, spans = _scan(data, counters, accept_sysid, signing)
    out = []
    for kind, start, _total, plen, status in spans.tolist():
        if status == _codec.ACCEPTED:
            cls = _KINDS[kind]
            payload = data[start + 10:start + 10 + plen]
            out.append((cls.id, payload + bytes(cls.unpacker.size - plen)))
    return out


_KINDS = (_ODOM, _LPOS, _HACT)


# Physical ranges of the plant-link values (docs/protocol.md, "Validation"): in
# seaskim._codec, the only copy (re-exported here). A value outside them (or NaN/inf where
# none is allowed) makes the datagram bad: counted out_of_range, never decoded. The bounds
# are far outside any flight (the plant stops at V > 500 m/s) and small enough that every
# telemetry field (int32 mm/cm, degE7, float32) can carry them.
MAX_STAMP_US = _codec.MAX_STAMP_US
MAX_ABS_POSITION_M = _codec.MAX_ABS_POSITION_M
MAX_ABS_HEIGHT_M = _codec.MAX_ABS_HEIGHT_M
MAX_ABS_SPEED_M_S = _codec.MAX_ABS_SPEED_M_S
MAX_ABS_RATE_RAD_S = _codec.MAX_ABS_RATE_RAD_S
MAX_ABS_CONTROL = _codec.MAX_ABS_CONTROL


def sensors_in_range(w: SensorWire) -> bool:
    """True if every value of ``w`` is finite and inside its physical range; the radar
    values (z, vz) may also be NaN (no return: a dropout), never inf."""
    return bool(_codec.sensors_ok(w.time_usec, w.radar_z_m, w.radar_vz_m_s, w.q_w, w.q_y,
                                  w.pitchspeed_rad_s, w.x_m, w.z_m, w.vx_m_s, w.vz_m_s))


def decode_sensor_datagram(data: bytes, counters: LinkCounters,
                           accept_sysid: int | None = None,
                           signing: LinkSigning | None = None) -> SensorWire | None:
    """Autopilot side: a datagram -> SensorWire, or None unless both messages of one stamp
    arrived intact with every value in range (:func:`sensors_in_range`)."""
    key, _, streams = _signing_arrays(signing)
    r = _codec.decode_sensor_bytes(data, -1 if accept_sysid is None else accept_sysid, key,
                                   streams)
    verdict, v = r[0], r[1:12]
    _add_counts(counters, r[12:])
    if verdict == _codec.SENSOR_NONE:
        return None
    if verdict == _codec.SENSOR_OUT_OF_RANGE:
        counters.out_of_range += 1
        return None
    return SensorWire(int(v[0]), *v[1:10], int(v[10]))


def decode_actuator_datagram(data: bytes, counters: LinkCounters,
                             accept_sysid: int | None = None,
                             signing: LinkSigning | None = None) -> ActuatorWire | None:
    """Plant side: a datagram -> the last HIL_ACTUATOR_CONTROLS in it whose controls are
    finite and within MAX_ABS_CONTROL, or None."""
    key, _, streams = _signing_arrays(signing)
    r = _codec.decode_actuator_bytes(data, -1 if accept_sysid is None else accept_sysid, key,
                                     streams)
    found, bad, t, c0, c1 = r[:5]
    _add_counts(counters, r[5:])
    counters.out_of_range += bad
    if not found:
        return None
    return ActuatorWire(int(t), c0, c1)


def warm_up() -> float:
    """Compile (or load from numba's cache) every compiled path of the plant link once: both
    messages encoded and decoded, unsigned and signed, and the rounding both ways. A process
    calls it before it takes part in the lockstep, so that the first exchange of a fresh
    install does not wait for the compiler (seconds) and time out. Returns the seconds it
    took (~0.3 s with a warm cache)."""
    t0 = time.perf_counter()
    counters = LinkCounters()
    w = sensor_wire(10_000, 15.0, -0.1, 250.0, 15.5, 25.0, 0.01, 0.07, 0.001)
    decode_sensors(w)
    a = actuator_wire(10_000, 300.0, 0.01)
    decode_actuators(a)
    for signing in (None, LinkSigning(bytes(32), timestamp=1)):
        check = LinkSigning(bytes(32), timestamp=0) if signing is not None else None
        decode_sensor_datagram(encode_sensors(w, 0, 1, 1, signing), counters, 1, check)
        decode_actuator_datagram(encode_actuators(a, 0, 1, 1, signing), counters, 1, check)
    return time.perf_counter() - t0
