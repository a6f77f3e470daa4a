"""Plant-link signing in the compiled codec against independent peers: pymavlink's own signing
(bytes and decoding) and hashlib for the raw signature; forged, altered, replayed and
wrong-key frames counted; the fixed stream table's eviction rule."""

from __future__ import annotations

import hashlib
import math
import struct

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from seaskim import _codec, wire
from seaskim.wire import LinkCounters, LinkSigning

SYS, COMP = 1, 200
KEY, OTHER_KEY = bytes(range(32)), bytes(range(1, 33))
T0 = 123_456_789_012  # a signing timestamp (10 us units since 2015)


def _sample() -> wire.SensorWire:
    return wire.sensor_wire(1_230_000, 14.7, -0.31, 812.5, 15.2, 25.1, -0.012, 0.071,
                            0.004)._replace(session=3)


def _pymavlink(link_id: int, timestamp: int, key: bytes = KEY) -> mavlink.MAVLink:
    mav = mavlink.MAVLink(None, srcSystem=SYS, srcComponent=COMP)
    mav.signing.secret_key = key
    mav.signing.link_id = link_id
    mav.signing.timestamp = timestamp
    mav.signing.sign_outgoing = True
    return mav


def _pymavlink_sensor_frames(w: wire.SensorWire, seq: int, link_id: int,
                             timestamp: int) -> bytes:
    """The sensor datagram as pymavlink packs and signs it (both frames one timestamp)."""
    mav = _pymavlink(link_id, timestamp)
    mav.seq = seq
    nan21 = [math.nan] + [0.0] * 20
    odom = mavlink.MAVLink_odometry_message(
        w.time_usec, mavlink.MAV_FRAME_LOCAL_FRD, mavlink.MAV_FRAME_LOCAL_FRD, w.x_m, 0.0,
        w.radar_z_m, [w.q_w, 0.0, w.q_y, 0.0], w.vx_m_s, 0.0, w.radar_vz_m_s, 0.0,
        w.pitchspeed_rad_s, 0.0, nan21, nan21, w.session, mavlink.MAV_ESTIMATOR_TYPE_LIDAR,
        100)
    lpos = mavlink.MAVLink_local_position_ned_message(w.time_usec // 1000, w.x_m, 0.0, w.z_m,
                                                      w.vx_m_s, 0.0, w.vz_m_s)
    first = odom.pack(mav)
    mav.signing.timestamp = timestamp  # pymavlink steps it per frame; ours per datagram
    mav.seq = seq + 1  # (pymavlink steps seq in send(), not pack())
    return first + lpos.pack(mav)


def _pymavlink_actuator_frame(a: wire.ActuatorWire, seq: int, link_id: int,
                              timestamp: int) -> bytes:
    mav = _pymavlink(link_id, timestamp)
    mav.seq = seq
    hact = mavlink.MAVLink_hil_actuator_controls_message(
        a.time_usec, [a.throttle, a.elevator] + [0.0] * 14,
        mavlink.MAV_MODE_FLAG_HIL_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED,
        mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP)
    return hact.pack(mav)


def _frames(data: bytes) -> list[bytes]:
    out, i = [], 0
    while i < len(data):
        n = 12 + data[i + 1] + (13 if data[i + 2] & 1 else 0)
        out.append(data[i:i + n])
        i += n
    return out


# ---- bytes --------------------------------------------------------------------------------


@pytest.mark.parametrize("link_id", [0, 7, 255])
@pytest.mark.parametrize("timestamp", [0, T0, 2**48 - 2])
def test_signed_bytes_are_pymavlinks(link_id: int, timestamp: int) -> None:
    """Given the same messages, link id and timestamp, our signed datagrams are byte for byte
    what pymavlink signs; the LinkSigning timestamp advances by one per datagram."""
    s = LinkSigning(KEY, link_id=link_id, timestamp=timestamp)
    w = _sample()
    assert wire.encode_sensors(w, 9, SYS, COMP, s) == _pymavlink_sensor_frames(
        w, 9, link_id, timestamp + 1)
    assert s.timestamp == timestamp + 1 and s.link_id == link_id
    a = wire.actuator_wire(1_230_000, 321.0, -0.2)
    assert wire.encode_actuators(a, 4, SYS, COMP, s) == _pymavlink_actuator_frame(
        a, 4, link_id, timestamp + 2)
    assert s.timestamp == timestamp + 2


def test_signed_frames_are_the_unsigned_ones_plus_a_hashlib_signature() -> None:
    """Each signed frame is the unsigned frame with incompat flag 0x01 and its CRC, then link
    id, 48-bit timestamp and the first 6 bytes of sha256(key + frame + tail)."""
    s = LinkSigning(KEY, link_id=3, timestamp=T0)
    w = _sample()
    signed = _frames(wire.encode_sensors(w, 0, SYS, COMP, s))
    unsigned = _frames(wire.encode_sensors(w, 0, SYS, COMP))
    tail = struct.pack("<BQ", 3, T0 + 1)[:7]
    for f, u in zip(signed, unsigned, strict=True):
        body = f[:-13]
        assert body[2] == 1 and body[:2] + body[3:-2] == u[:2] + u[3:-2]
        assert f[-13:-6] == tail
        assert f[-6:] == hashlib.sha256(KEY + f[:-6]).digest()[:6]
    assert s.sign(signed[0][:-13], tail) == signed[0]


def test_sign_frame_and_check_frame_compiled() -> None:
    body = _frames(wire.encode_sensors(_sample(), 0, SYS, COMP, LinkSigning(KEY)))[0][:-13]
    buf = np.zeros(len(body) + 13 + 5, np.uint8)
    buf[5:5 + len(body)] = np.frombuffer(body, np.uint8)
    key = np.frombuffer(KEY, np.uint8).copy()
    assert _codec.sign_frame(buf, 5, len(body), key, 9, T0) == len(body) + 13
    total = len(body) + 13
    assert bytes(buf[5 + total - 6:5 + total]) == hashlib.sha256(
        KEY + bytes(buf[5:5 + total - 6])).digest()[:6]
    streams = np.full((4, 4), -1, np.int64)
    assert _codec.check_frame(buf, 5, total, key, streams) == _codec.CHECK_OK
    assert streams[0].tolist() == [9, SYS, COMP, T0]
    other = np.frombuffer(OTHER_KEY, np.uint8).copy()
    assert _codec.check_frame(buf, 5, total, other, streams) == _codec.CHECK_BAD_SIGNATURE


# ---- decoding -----------------------------------------------------------------------------


def test_frames_pymavlink_signed_decode_with_ours() -> None:
    w = _sample()
    data = _pymavlink_sensor_frames(w, 0, 2, T0)
    c = LinkCounters()
    rx = LinkSigning(KEY)
    got = wire.decode_sensor_datagram(data, c, SYS, rx)
    assert got is not None and got.time_usec == w.time_usec
    assert [tuple(struct.pack("<d", v)) for v in got[1:10]] == [
        tuple(struct.pack("<d", v)) for v in w[1:10]]
    assert c.frames_ok == 2 and c.dropped == 0
    a = wire.actuator_wire(99, 500.0, 0.3)
    assert wire.decode_actuator_datagram(_pymavlink_actuator_frame(a, 0, 2, T0 + 5), c, SYS,
                                         LinkSigning(KEY)) == a
    # and pymavlink checks ours (a fresh parser per frame: pymavlink refuses an equal
    # timestamp on a stream, which the plant link accepts, docs/protocol.md)
    for f, name in zip(_frames(wire.encode_sensors(w, 0, SYS, COMP, LinkSigning(KEY))),
                       ["ODOMETRY", "LOCAL_POSITION_NED"], strict=True):
        msgs = _pymavlink(0, 0).parse_buffer(f)
        assert msgs is not None and [m.get_type() for m in msgs] == [name]
        assert msgs[0].get_signed()
    with pytest.raises(mavlink.MAVError, match="signature"):
        _pymavlink(0, 0, OTHER_KEY).parse_buffer(wire.encode_actuators(a, 0, SYS, COMP,
                                                                       LinkSigning(KEY)))


def test_wrong_key_altered_and_forged_frames_are_counted_bad_signature() -> None:
    rx = LinkSigning(KEY)
    c = LinkCounters()
    assert wire.decode_sensor_datagram(
        wire.encode_sensors(_sample(), 0, SYS, COMP, LinkSigning(OTHER_KEY)), c, SYS, rx) is None
    assert c.bad_signature == 2 and c.frames_ok == 0
    good = bytearray(wire.encode_actuators(wire.actuator_wire(5, 1.0, 0.0), 0, SYS, COMP,
                                           LinkSigning(KEY, timestamp=T0)))
    for pos in (20, len(good) - 13, len(good) - 1):  # payload (CRC fixed), tail, signature
        bad = bytearray(good)
        bad[pos] ^= 0x40
        if pos < len(good) - 13:  # re-CRC so that only the signature can catch it
            n = 10 + bad[1]
            crc = _codec.crc_x25(np.frombuffer(bytes(bad), np.uint8), 1, n,
                                 mavlink.MAVLink_hil_actuator_controls_message.crc_extra)
            bad[n], bad[n + 1] = crc & 0xFF, crc >> 8
        c = LinkCounters()
        assert wire.decode_actuator_datagram(bytes(bad), c, SYS, rx) is None
        assert c.bad_signature == 1 and c.dropped == 1, pos
    assert rx.streams[:, 0].tolist() == [-1] * _codec.STREAMS_MAX  # nothing recorded
    c = LinkCounters()
    assert wire.decode_actuator_datagram(bytes(good), c, SYS, rx) is not None
    assert c.frames_ok == 1 and c.dropped == 0


def test_replays_are_counted_and_equal_timestamps_pass() -> None:
    tx, rx = LinkSigning(KEY, timestamp=T0), LinkSigning(KEY)
    old = wire.encode_sensors(_sample(), 0, SYS, COMP, tx)
    new = wire.encode_sensors(_sample(), 2, SYS, COMP, tx)
    c = LinkCounters()
    assert wire.decode_sensor_datagram(old, c, SYS, rx) is not None
    assert wire.decode_sensor_datagram(new, c, SYS, rx) is not None
    assert wire.decode_sensor_datagram(new, c, SYS, rx) is not None  # equal: a duplicate
    assert wire.decode_sensor_datagram(old, c, SYS, rx) is None
    assert c.replay == 2 and c.frames_ok == 6
    # the Python wrapper agrees
    f = _frames(old)[0]
    assert rx.check(f, SYS, COMP) == "replay"
    assert rx.check(_frames(new)[0], SYS, COMP) is None
    assert LinkSigning(OTHER_KEY).check(f, SYS, COMP) == "bad_signature"


def test_unsigned_link_ignores_signatures_and_signed_link_counts_unsigned() -> None:
    c = LinkCounters()
    signed = wire.encode_sensors(_sample(), 0, SYS, COMP, LinkSigning(OTHER_KEY))
    assert wire.decode_sensor_datagram(signed, c, SYS) is not None
    c = LinkCounters()
    assert wire.decode_sensor_datagram(wire.encode_sensors(_sample(), 0, SYS, COMP), c, SYS,
                                       LinkSigning(KEY)) is None
    assert c.unsigned == 2 and c.dropped == 2


def test_iter_frames_checks_signatures() -> None:
    rx = LinkSigning(KEY)
    c = LinkCounters()
    data = wire.encode_sensors(_sample(), 0, SYS, COMP, LinkSigning(KEY))
    data += wire.encode_actuators(wire.actuator_wire(5, 1.0, 0.0), 0, SYS, COMP,
                                  LinkSigning(OTHER_KEY))
    ids = [m for m, _ in wire.iter_frames(data, c, SYS, rx)]
    assert ids == [331, 32] and c.bad_signature == 1 and c.frames_ok == 2


# ---- the stream table ---------------------------------------------------------------------


def _signed_from(sysid: int, timestamp: int) -> bytes:
    return wire.encode_actuators(wire.actuator_wire(5, 1.0, 0.0), 0, sysid, COMP,
                                 LinkSigning(KEY, timestamp=timestamp - 1))


def test_stream_table_full_evicts_the_smallest_timestamp() -> None:
    """Given a full table, a new stream replaces the row with the smallest timestamp: that
    stream's old frames pass again (its protection is lost); the others stay protected."""
    rx = LinkSigning(KEY)
    n = _codec.STREAMS_MAX
    c = LinkCounters()
    for s in range(n):  # sysid s + 1 at timestamp 1000 + s (sysid 1 the oldest)
        assert wire.decode_actuator_datagram(_signed_from(s + 1, 1000 + s), c, None,
                                             rx) is not None
    assert sorted(rx.streams[:, 1].tolist()) == list(range(1, n + 1))
    assert wire.decode_actuator_datagram(_signed_from(n + 1, 5000), c, None, rx) is not None
    assert sorted(rx.streams[:, 1].tolist()) == list(range(2, n + 2))  # sysid 1 evicted
    c = LinkCounters()
    assert wire.decode_actuator_datagram(_signed_from(1, 10), c, None, rx) is not None
    assert c.replay == 0  # evicted: no longer known
    assert wire.decode_actuator_datagram(_signed_from(3, 10), c, None, rx) is None
    assert c.replay == 1  # still in the table


def test_stream_recorded_only_after_the_signature_checks() -> None:
    rx = LinkSigning(KEY)
    forged = wire.encode_actuators(wire.actuator_wire(5, 1.0, 0.0), 0, SYS, COMP,
                                   LinkSigning(OTHER_KEY, timestamp=2**47))
    c = LinkCounters()
    assert wire.decode_actuator_datagram(forged, c, SYS, rx) is None and c.bad_signature == 1
    assert wire.decode_actuator_datagram(_signed_from(SYS, 1), c, SYS, rx) is not None


def test_the_codec_cache_stamp_covers_the_hash_module() -> None:
    """The cached codec is stale when seaskim/_sha256.py changes (its helpers are compiled
    into the codec's functions)."""
    from seaskim import _sha256

    stamp = _codec.scan_frames._cache._impl.locator.get_source_stamp()  # type: ignore[attr-defined]
    for mod in (_codec, _sha256):
        with open(mod.__file__, "rb") as f:  # type: ignore[arg-type]
            assert hashlib.sha256(f.read()).digest() in stamp, mod.__name__
