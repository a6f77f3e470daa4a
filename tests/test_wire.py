"""The plant link on the wire: values, bytes, pymavlink interoperability, robustness."""

from __future__ import annotations

import math
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from seaskim import wire
from seaskim.wire import (
    MAX_STAMP_US,
    LinkCounters,
    SensorWire,
    actuator_wire,
    decode_actuator_datagram,
    decode_actuators,
    decode_sensor_datagram,
    decode_sensors,
    encode_actuators,
    encode_sensors,
    sensor_wire,
)

SYS, COMP = 1, 200


def _bits(values: tuple[object, ...]) -> tuple[object, ...]:
    """Values with floats replaced by their float32 bit pattern (so NaN == NaN)."""
    return tuple(struct.pack("<f", v) if isinstance(v, float) else v for v in values)


def _sample_sensor(t_us: int = 1_230_000, radar_h: float = 14.7) -> SensorWire:
    return sensor_wire(t_us, radar_h, -0.31, 812.5, 15.2, 25.1, -0.012, 0.071, 0.004)


def _frame_len(data: bytes, start: int = 0) -> int:
    return 12 + data[start + 1] + (13 if data[start + 2] & 1 else 0)


finite = st.floats(-1e4, 1e4, allow_nan=False, width=64)
sensor_inputs = st.tuples(
    st.integers(0, MAX_STAMP_US), st.floats(-10.0, 500.0) | st.just(math.nan), finite,
    finite, finite, st.floats(1.0, 100.0), st.floats(-1.5, 1.5), st.floats(-1.5, 1.5),
    st.floats(-5.0, 5.0))


# ---- values ----------------------------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(inputs=sensor_inputs, seq=st.integers(0, 255), sysid=st.integers(1, 255),
       compid=st.integers(0, 255), session=st.integers(0, 255))
def test_sensor_datagram_round_trips_exactly(inputs: tuple[float, ...], seq: int, sysid: int,
                                             compid: int, session: int) -> None:
    """Given any measurement (radar NaN on a dropout) and session id, when encoded and decoded,
    then the decoder returns exactly the SensorWire values (float32 bits, the session as an
    integer), two frames, nothing dropped."""
    w = sensor_wire(*inputs)._replace(session=session)  # type: ignore[arg-type]
    counters = LinkCounters()
    got = decode_sensor_datagram(encode_sensors(w, seq, sysid, compid), counters, sysid)
    assert got is not None
    assert got.time_usec == w.time_usec
    assert _bits(tuple(got)) == _bits(tuple(w))
    assert counters.frames_ok == 2 and counters.dropped == 0


@settings(max_examples=200, deadline=None)
@given(t_us=st.integers(0, MAX_STAMP_US), thrust=st.floats(-100.0, 900.0),
       elevator=st.floats(-1.0, 1.0), seq=st.integers(0, 255))
def test_actuator_datagram_round_trips_exactly(t_us: int, thrust: float, elevator: float,
                                               seq: int) -> None:
    """Given any command, when encoded and decoded, then the ActuatorWire comes back exactly."""
    w = actuator_wire(t_us, thrust, elevator)
    counters = LinkCounters()
    got = decode_actuator_datagram(encode_actuators(w, seq, SYS, COMP), counters, SYS)
    assert got == w
    assert counters.frames_ok == 1 and counters.dropped == 0


@settings(max_examples=200, deadline=None)
@given(inputs=sensor_inputs)
def test_sensor_wire_conventions(inputs: tuple[float, ...]) -> None:
    """Given SI values, when put on the wire and decoded, then h, hdot, V, gamma, theta, q, x,
    h_cal come back to float32 precision (z = -h, vz = -hdot, pitch as a quaternion)."""
    t_us, h, hdot, x, h_cal, v, gamma, theta, q = inputs
    d = decode_sensors(sensor_wire(*inputs))  # type: ignore[arg-type]
    rel = 2e-7
    assert d.t_s == pytest.approx(t_us * 1e-6, rel=1e-15)
    if math.isnan(h):
        assert math.isnan(d.h_m)
    else:
        assert d.h_m == pytest.approx(h, rel=rel, abs=1e-30)
    assert d.hdot_m_s == pytest.approx(hdot, rel=rel, abs=1e-30)
    assert d.x_m == pytest.approx(x, rel=rel, abs=1e-30)
    assert d.h_cal_m == pytest.approx(h_cal, rel=rel, abs=1e-30)
    assert d.v_m_s == pytest.approx(v, rel=4 * rel, abs=1e-30)
    assert d.gamma_rad == pytest.approx(gamma, abs=4 * rel)
    assert d.theta_rad == pytest.approx(theta, abs=4 * rel)
    assert d.q_rad_s == pytest.approx(q, rel=rel, abs=1e-30)


def test_actuator_full_scale() -> None:
    """Given 800 N and 30 deg, when put on the wire, then the controls are 1.0 and the plant
    decodes them back (float32 rounding of the scale only)."""
    w = actuator_wire(5, 800.0, math.radians(30.0))
    assert (w.throttle, w.elevator) == (1.0, 1.0)
    assert decode_actuators(w) == pytest.approx((800.0, math.radians(30.0)), rel=1e-15)
    assert decode_actuators(actuator_wire(5, 123.4, -0.1)) == pytest.approx((123.4, -0.1),
                                                                            rel=1e-7)


# ---- pymavlink interoperability --------------------------------------------------------


@pytest.mark.parametrize("radar_h", [14.7, math.nan])
def test_sensor_bytes_decode_with_pymavlink(radar_h: float) -> None:
    """Given our sensor datagram, when pymavlink parses it, then it sees ODOMETRY and
    LOCAL_POSITION_NED from our system with the same field values, frames and quality."""
    w = _sample_sensor(radar_h=radar_h)._replace(session=42)
    data = encode_sensors(w, 17, SYS, COMP)
    msgs = mavlink.MAVLink(None).parse_buffer(data)
    assert msgs is not None and [m.get_type() for m in msgs] == ["ODOMETRY",
                                                                  "LOCAL_POSITION_NED"]
    odom, lpos = msgs
    assert [m.get_srcSystem() for m in msgs] == [SYS, SYS]
    assert [m.get_srcComponent() for m in msgs] == [COMP, COMP]
    assert [m.get_seq() for m in msgs] == [17, 18]
    assert odom.time_usec == w.time_usec
    assert _bits((odom.x, odom.z, odom.vx, odom.vz, odom.pitchspeed)) == _bits(
        (w.x_m, w.radar_z_m, w.vx_m_s, w.radar_vz_m_s, w.pitchspeed_rad_s))
    assert list(odom.q) == pytest.approx([w.q_w, 0.0, w.q_y, 0.0], abs=0.0)
    assert odom.frame_id == odom.child_frame_id == mavlink.MAV_FRAME_LOCAL_FRD
    assert odom.estimator_type == mavlink.MAV_ESTIMATOR_TYPE_LIDAR
    assert odom.quality == (0 if math.isnan(radar_h) else 100)
    assert odom.reset_counter == 42
    assert math.isnan(odom.pose_covariance[0]) and math.isnan(odom.velocity_covariance[0])
    assert lpos.time_boot_ms == w.time_usec // 1000
    assert _bits((lpos.x, lpos.z, lpos.vx, lpos.vz)) == _bits((w.x_m, w.z_m, w.vx_m_s, w.vz_m_s))


def test_actuator_bytes_decode_with_pymavlink() -> None:
    """Given our actuator datagram, when pymavlink parses it, then HIL_ACTUATOR_CONTROLS carries
    the stamp, controls[0:2], the LOCKSTEP flag and HIL|ARMED mode."""
    w = actuator_wire(1_230_000, 321.0, -0.2)
    msgs = mavlink.MAVLink(None).parse_buffer(encode_actuators(w, 3, SYS, COMP))
    assert msgs is not None and len(msgs) == 1
    m = msgs[0]
    assert m.get_type() == "HIL_ACTUATOR_CONTROLS"
    assert m.time_usec == w.time_usec
    assert _bits((m.controls[0], m.controls[1])) == _bits((w.throttle, w.elevator))
    assert list(m.controls[2:]) == [0.0] * 14
    assert m.flags == mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
    assert m.mode == mavlink.MAV_MODE_FLAG_HIL_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED


def test_pymavlink_bytes_decode_with_ours() -> None:
    """Given the same messages packed by pymavlink, when our decoders read them, then they give
    the same SensorWire / ActuatorWire."""
    w = _sample_sensor()
    mav = mavlink.MAVLink(None, srcSystem=SYS, srcComponent=COMP)
    nan21 = [math.nan] + [0.0] * 20
    odom = mavlink.MAVLink_odometry_message(
        w.time_usec, mavlink.MAV_FRAME_LOCAL_FRD, mavlink.MAV_FRAME_LOCAL_FRD, w.x_m, 0.0,
        w.radar_z_m, [w.q_w, 0.0, w.q_y, 0.0], w.vx_m_s, 0.0, w.radar_vz_m_s, 0.0,
        w.pitchspeed_rad_s, 0.0, nan21, nan21, 0, mavlink.MAV_ESTIMATOR_TYPE_LIDAR, 100)
    lpos = mavlink.MAVLink_local_position_ned_message(w.time_usec // 1000, w.x_m, 0.0, w.z_m,
                                                      w.vx_m_s, 0.0, w.vz_m_s)
    data = odom.pack(mav) + lpos.pack(mav)
    counters = LinkCounters()
    got = decode_sensor_datagram(data, counters, SYS)
    assert got is not None and _bits(tuple(got)) == _bits(tuple(w))
    a = actuator_wire(99, 500.0, 0.3)
    hact = mavlink.MAVLink_hil_actuator_controls_message(
        a.time_usec, [a.throttle, a.elevator] + [0.0] * 14, 0,
        mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP)
    assert decode_actuator_datagram(hact.pack(mav), counters, SYS) == a
    assert counters.frames_ok == 3 and counters.dropped == 0


# ---- robustness ------------------------------------------------------------------------


@settings(max_examples=500, deadline=None)
@given(data=st.binary(max_size=400), accept=st.none() | st.integers(0, 255))
def test_decoding_arbitrary_bytes_never_raises(data: bytes, accept: int | None) -> None:
    """Given arbitrary bytes, when decoded as either datagram, then nothing raises; any result
    is None unless some frame passed its CRC, and every counter is non-negative."""
    for decode in (decode_sensor_datagram, decode_actuator_datagram):
        counters = LinkCounters()
        result = decode(data, counters, accept)
        assert result is None or counters.frames_ok >= 1
        assert min(counters.frames_ok, counters.bad_crc, counters.malformed,
                   counters.unknown_msg, counters.wrong_system) >= 0


@settings(max_examples=200, deadline=None)
@given(data=st.binary(min_size=1, max_size=300), stx=st.booleans())
def test_random_bytes_are_counted_as_dropped(data: bytes, stx: bool) -> None:
    """Given random bytes (optionally starting with the MAVLink 2 start byte), when decoded,
    then no sample comes out and the garbage is counted as dropped."""
    if stx:
        data = b"\xfd" + data
    counters = LinkCounters()
    assert decode_sensor_datagram(data, counters) is None
    assert counters.frames_ok == 0
    assert counters.dropped >= 1


@settings(max_examples=100, deadline=None)
@given(junk=st.binary(max_size=60).filter(lambda b: 0xFD not in b))
def test_leading_junk_without_start_byte_is_skipped(junk: bytes) -> None:
    """Given junk with no start byte before a valid datagram, when decoded, then the sample
    still comes out and the junk is counted as malformed (once)."""
    w = _sample_sensor()
    counters = LinkCounters()
    got = decode_sensor_datagram(junk + encode_sensors(w, 0, SYS, COMP), counters, SYS)
    assert got is not None and _bits(tuple(got)) == _bits(tuple(w))
    assert counters.malformed == (1 if junk else 0)


def test_every_truncation_is_dropped_and_counted() -> None:
    """Given a valid sensor datagram, when cut at any length, then no sample comes out, and the
    cut frame is counted as malformed (a cut exactly between the frames leaves one intact
    frame and nothing to count)."""
    data = encode_sensors(_sample_sensor(), 0, SYS, COMP)
    first = _frame_len(data)
    for n in range(1, len(data)):
        counters = LinkCounters()
        assert decode_sensor_datagram(data[:n], counters, SYS) is None, n
        if n == first:
            assert counters.frames_ok == 1 and counters.dropped == 0
        else:
            assert counters.malformed >= 1, n
    act = encode_actuators(actuator_wire(1, 10.0, 0.0), 0, SYS, COMP)
    for n in range(1, len(act)):
        counters = LinkCounters()
        assert decode_actuator_datagram(act[:n], counters, SYS) is None
        assert counters.malformed >= 1 and counters.frames_ok == 0


@pytest.mark.parametrize("which", ["odom", "lpos"])
@pytest.mark.parametrize("offset", [-2, -1])
def test_flipped_crc_bytes_are_dropped_and_counted(which: str, offset: int) -> None:
    """Given a sensor datagram with one CRC byte flipped in one frame, when decoded, then no
    sample comes out and bad_crc counts it; the other frame still passes."""
    data = bytearray(encode_sensors(_sample_sensor(), 0, SYS, COMP))
    first = _frame_len(bytes(data))
    pos = (first if which == "odom" else len(data)) + offset
    data[pos] ^= 0x5A
    counters = LinkCounters()
    assert decode_sensor_datagram(bytes(data), counters, SYS) is None
    assert counters.bad_crc == 1
    assert counters.frames_ok == 1


@settings(max_examples=200, deadline=None)
@given(pos=st.integers(10, 10_000), mask=st.integers(1, 255))
def test_any_flipped_payload_byte_is_caught_by_the_crc(pos: int, mask: int) -> None:
    """Given an actuator datagram with any payload or CRC byte altered, when decoded, then it is
    dropped as bad_crc."""
    data = bytearray(encode_actuators(actuator_wire(7, 400.0, 0.1), 0, SYS, COMP))
    pos = 10 + (pos - 10) % (len(data) - 10)
    data[pos] ^= mask
    counters = LinkCounters()
    assert decode_actuator_datagram(bytes(data), counters, SYS) is None
    assert counters.bad_crc >= 1 and counters.frames_ok == 0


def test_unknown_message_is_skipped_and_counted() -> None:
    """Given a HEARTBEAT (valid, but not a plant-link message) before a sensor datagram, when
    decoded, then the HEARTBEAT is counted as unknown_msg and the sample still comes out."""
    mav = mavlink.MAVLink(None, srcSystem=SYS, srcComponent=COMP)
    hb = mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_FIXED_WING,
                                           mavlink.MAV_AUTOPILOT_GENERIC, 0, 0, 0, 3).pack(mav)
    counters = LinkCounters()
    assert decode_sensor_datagram(hb, counters, SYS) is None
    assert counters.unknown_msg == 1 and counters.frames_ok == 0
    w = _sample_sensor()
    counters = LinkCounters()
    got = decode_sensor_datagram(hb + encode_sensors(w, 0, SYS, COMP) + hb, counters, SYS)
    assert got is not None and _bits(tuple(got)) == _bits(tuple(w))
    assert counters.unknown_msg == 2 and counters.frames_ok == 2


def test_wrong_system_id_is_dropped_and_counted() -> None:
    """Given frames from system 7, when the decoder accepts only system 1, then no sample comes
    out and both frames count as wrong_system; accepting any system takes them."""
    data = encode_sensors(_sample_sensor(), 0, 7, COMP)
    counters = LinkCounters()
    assert decode_sensor_datagram(data, counters, 1) is None
    assert counters.wrong_system == 2 and counters.frames_ok == 0
    assert decode_sensor_datagram(data, LinkCounters(), None) is not None
    act = encode_actuators(actuator_wire(1, 1.0, 0.0), 0, 7, COMP)
    counters = LinkCounters()
    assert decode_actuator_datagram(act, counters, 1) is None
    assert counters.wrong_system == 1


def test_messages_of_different_stamps_do_not_make_a_sample() -> None:
    """Given ODOMETRY of one frame and LOCAL_POSITION_NED of another, when decoded together,
    then no sample comes out (both must belong to one stamp)."""
    a = encode_sensors(_sample_sensor(t_us=1_000_000), 0, SYS, COMP)
    b = encode_sensors(_sample_sensor(t_us=1_010_000), 2, SYS, COMP)
    mixed = a[:_frame_len(a)] + b[_frame_len(b):]
    counters = LinkCounters()
    assert decode_sensor_datagram(mixed, counters, SYS) is None
    assert counters.frames_ok == 2


def test_trailing_zeros_are_truncated_on_the_wire() -> None:
    """Given a payload ending in zeros (MAVLink 2 truncation), when framed, then the length byte
    excludes them, and a radar dropout's ODOMETRY (last byte quality = 0) still decodes."""
    payload = bytes([1, 2, 3]) + bytes(10)
    f = wire.frame(mavlink.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS, 0, payload, 0, SYS, COMP)
    assert f[1] == 3 and len(f) == 12 + 3
    w = sensor_wire(10_000, math.nan, 0.0, 5.0, 20.0, 25.0, 0.0, 0.07, 0.0)  # level, dropout
    data = encode_sensors(w, 0, SYS, COMP)
    assert data[1] == wire._ODOM_S.size - 1  # quality 0 (no radar return) is not sent
    got = decode_sensor_datagram(data, LinkCounters(), SYS)
    assert got is not None and _bits(tuple(got)) == _bits(tuple(w))


@pytest.mark.parametrize(("rate_hz", "period_us"), [(100.0, 10_000), (1000.0, 1000), (50.0, 20_000),
                                                    (1e6, 1)])
def test_frame_period_is_whole_microseconds(rate_hz: float, period_us: int) -> None:
    assert wire.frame_period_us(rate_hz) == period_us


@pytest.mark.parametrize("rate_hz", [0.0, -100.0, math.nan, math.inf, 30.0, 3e6])
def test_frame_period_refuses_rates_without_a_whole_microsecond_period(rate_hz: float) -> None:
    with pytest.raises(ValueError, match="frame rate"):
        wire.frame_period_us(rate_hz)


def test_compiled_codec_constants_and_crc_match_pymavlink() -> None:
    """The compiled codec's ids, CRC extras and lengths are pymavlink's generated ones, and
    its CRC is pymavlink's x25crc (an independent implementation) on random bytes."""
    import numpy as np
    from pymavlink.generator.mavcrc import x25crc

    from seaskim import _codec

    classes = (mavlink.MAVLink_odometry_message, mavlink.MAVLink_local_position_ned_message,
               mavlink.MAVLink_hil_actuator_controls_message)
    assert _codec.KINDS == tuple(c.id for c in classes)
    assert _codec._CRC_EXTRA == tuple(c.crc_extra for c in classes)
    assert _codec._FULL_LEN == tuple(c.unpacker.size for c in classes)
    rng = np.random.default_rng(0)
    for n in (0, 1, 9, 100, 300):
        data = rng.integers(0, 256, n, dtype=np.uint8)
        extra = int(rng.integers(0, 256))
        ref = x25crc(bytes(data))
        ref.accumulate(bytes((extra,)))
        assert _codec.crc_x25(data, 0, n, extra) == ref.crc
