"""The plant link's byte work compiled with numba: MAVLink 2 framing, CRC, payload fields
and the range checks of the three plant-link messages (``seaskim.wire`` is its interface).

Why compiled: the codec runs twice per frame on each side of the lockstep; in Python it cost
about 8 us to decode a sensor datagram and 4 us to encode one (benchmarks/lockstep.py,
docs/benchmarks.md), a third of the exchange. Here the whole decode is one call. Signing
done in Python (hashlib, the frames sliced and checked one by one) cost another ~20 us per
exchange; here a signed datagram is one call too.

Byte layouts are the messages' MAVLink wire order (fields sorted by size), from pymavlink's
generated formats (checked in tests/test_wire.py):

- ODOMETRY (331, 233 bytes): time_usec u64 @0, x @8, y @12, z @16, q[4] @20, vx @36,
  vy @40, vz @44, rollspeed @48, pitchspeed @52, yawspeed @56, pose_covariance[21] @60,
  velocity_covariance[21] @144, frame_id @228, child_frame_id @229, reset_counter @230,
  estimator_type @231, quality (int8) @232.
- LOCAL_POSITION_NED (32, 28 bytes): time_boot_ms u32 @0, x @4, y @8, z @12, vx @16,
  vy @20, vz @24.
- HIL_ACTUATOR_CONTROLS (93, 81 bytes): time_usec u64 @0, flags u64 @8, controls[16] @16,
  mode u8 @80.

MAVLink 2 truncates trailing zero bytes of a payload: a field beyond the received length
reads as zero.

Signing (MAVLink 2 signing, docs/protocol.md "Plant-link signing") is done here too, so a
signed datagram is also one call: on iff the ``key`` argument has 32 bytes (unsigned callers
pass :data:`NO_KEY`, :data:`NO_SIG`, :data:`NO_STREAMS`). The state is arrays owned by
``wire.LinkSigning``: ``sig`` = (link id, timestamp of the last datagram sent) and
``streams``, the receiver's table of rows (link id, system id, component id, newest
timestamp), link id -1 a free row. The hash is OpenSSL's SHA-256 (``seaskim._sha256``).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from seaskim import _sha256
from seaskim._jit import cache_depends_on
from seaskim._sha256 import sha256_into

cache_depends_on(__file__, _sha256.__file__)

Buffer = NDArray[np.uint8] | bytes
"""What the scanner reads: a datagram as bytes or a uint8 array."""

STX = 0xFD
KINDS = (331, 32, 93)
"""Message ids the plant link knows, by kind index: ODOMETRY, LOCAL_POSITION_NED,
HIL_ACTUATOR_CONTROLS."""
K_ODOM, K_LPOS, K_HACT = 0, 1, 2
_CRC_EXTRA = (91, 185, 47)
_FULL_LEN = (233, 28, 81)

# counters (the order of wire.LinkCounters' fields)
(C_OK, C_BAD_CRC, C_MALFORMED, C_UNKNOWN, C_WRONG_SYSTEM, C_EMPTY, C_UNSIGNED,
 C_BAD_SIGNATURE, C_REPLAY) = range(9)
N_COUNTS = 9

# a span: kind, start, total length, payload length, status
S_KIND, S_START, S_TOTAL, S_PLEN, S_STATUS = range(5)
ACCEPTED = 0
"""Span status: every check passed (counted ok). The scanner returns only such spans."""

KEY_BYTES = 32
SIG_TAIL_BYTES = 13
"""What signing adds to a frame: link id (1), timestamp (6, 10 us units), signature (6)."""
STREAMS_MAX = 32
"""Rows of a receiver's stream table (``wire.LinkSigning.streams``)."""
CHECK_OK, CHECK_BAD_SIGNATURE, CHECK_REPLAY = range(3)
NO_KEY = np.zeros(0, np.uint8)
"""The ``key`` of an unsigned link."""
NO_SIG = np.zeros(2, np.int64)
"""The ``sig`` of an unsigned link (not touched)."""
NO_STREAMS = np.zeros((0, 4), np.int64)
"""The ``streams`` of an unsigned link."""
_SCRATCH_BYTES = 512  # ctx (128) + digest (32) + key and the longest frame (32 + 267 + 7)


@njit(cache=True)
def crc_x25(buf: Buffer, start: int, end: int, extra: int) -> int:
    """MAVLink's CRC-16/MCRF4XX of ``buf[start:end]`` followed by the message's CRC extra."""
    crc = 0xFFFF
    for i in range(start, end + 1):
        b = buf[i] if i < end else extra
        tmp = (b ^ (crc & 0xFF)) & 0xFF
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        crc = ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return crc


@njit(cache=True)
def _digest(buf: Buffer, start: int, n: int, key: NDArray[np.uint8],
            scratch: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """SHA-256(key + ``buf[start:start + n]``), in ``scratch`` (_SCRATCH_BYTES): the digest."""
    msg = scratch[160:]
    msg[:KEY_BYTES] = key
    for j in range(n):
        msg[KEY_BYTES + j] = buf[start + j]
    sha256_into(msg, KEY_BYTES + n, scratch[128:160], scratch[:128])
    return scratch[128:160]


@njit(cache=True)
def sign_frame(buf: NDArray[np.uint8], start: int, n: int, key: NDArray[np.uint8],
               link_id: int, timestamp: int) -> int:
    """Sign the frame of ``n`` bytes at ``buf[start]`` (framed with incompat flag 0x01,
    through its CRC): writes the link id, the 48-bit ``timestamp`` (10 us units) and the
    6-byte signature, the first bytes of SHA-256(key + frame + link id + timestamp), after
    it. Returns the signed frame's length, ``n + 13``."""
    t = start + n
    buf[t] = link_id & 0xFF
    for j in range(6):
        buf[t + 1 + j] = (timestamp >> (8 * j)) & 0xFF
    d = _digest(buf, start, n + 7, key, np.empty(_SCRATCH_BYTES, np.uint8))
    buf[t + 7:t + SIG_TAIL_BYTES] = d[:6]
    return n + SIG_TAIL_BYTES


@njit(cache=True)
def check_frame(buf: Buffer, start: int, total: int, key: NDArray[np.uint8],
                streams: NDArray[np.int64]) -> int:
    """Check the signed frame of ``total`` bytes at ``buf[start]``: CHECK_OK,
    CHECK_BAD_SIGNATURE (another key, or altered) or CHECK_REPLAY (its timestamp is older
    than the newest of its stream (link id, system, component) in ``streams``; equal is
    accepted). A stream's timestamp is recorded only once the signature checks out. A new
    stream takes a free row (link id -1), or when the table is full the row with the
    smallest timestamp (that stream's replay protection is lost; only frames signed with the
    key can evict)."""
    d = _digest(buf, start, total - 6, key, np.empty(_SCRATCH_BYTES, np.uint8))
    for j in range(6):
        if d[j] != buf[start + total - 6 + j]:
            return CHECK_BAD_SIGNATURE
    t = start + total - SIG_TAIL_BYTES
    link = int(buf[t])
    ts = 0
    for j in range(6):
        ts |= int(buf[t + 1 + j]) << (8 * j)
    sysid, compid = int(buf[start + 5]), int(buf[start + 6])
    free = oldest = -1
    for r in range(streams.shape[0]):
        if streams[r, 0] == link and streams[r, 1] == sysid and streams[r, 2] == compid:
            if ts < streams[r, 3]:
                return CHECK_REPLAY
            streams[r, 3] = ts
            return CHECK_OK
        if streams[r, 0] < 0:
            if free < 0:
                free = r
        elif oldest < 0 or streams[r, 3] < streams[oldest, 3]:
            oldest = r
    r = free if free >= 0 else oldest
    if r >= 0:
        streams[r, 0], streams[r, 1], streams[r, 2], streams[r, 3] = link, sysid, compid, ts
    return CHECK_OK


@njit(cache=True)
def scan_frames(buf: Buffer, accept_sysid: int, counts: NDArray[np.int64],
                key: NDArray[np.uint8], streams: NDArray[np.int64]) -> NDArray[np.int64]:
    """The frames of a datagram that pass (rows of S_*, all ACCEPTED), every drop counted in
    ``counts``.

    Garbage before or between frames is skipped to the next start byte (counted malformed);
    a short or cut frame ends the scan; a bad CRC resynchronises one byte on. Checks in order:
    known id, CRC, (signing on, ``key`` of 32 bytes: signed, else counted unsigned; then
    :func:`check_frame` against ``streams``), system id (``accept_sysid`` < 0: any), payload
    not longer than the message.
    """
    signing = key.shape[0] == KEY_BYTES
    n = len(buf)
    spans = np.empty((n // 12 + 1, 5), np.int64)
    k = 0
    if n == 0:
        counts[C_EMPTY] += 1
        return spans[:0]
    i = 0
    while i < n:
        if buf[i] != STX:
            counts[C_MALFORMED] += 1
            j = i + 1
            while j < n and buf[j] != STX:
                j += 1
            if j >= n:
                break
            i = j
        if n - i < 12:
            counts[C_MALFORMED] += 1
            break
        plen, incompat = int(buf[i + 1]), int(buf[i + 2])
        total = 12 + plen + (SIG_TAIL_BYTES if incompat & 1 else 0)
        if n - i < total:
            counts[C_MALFORMED] += 1
            break
        msg_id = int(buf[i + 7]) | (int(buf[i + 8]) << 8) | (int(buf[i + 9]) << 16)
        kind = -1
        for c in range(3):
            if KINDS[c] == msg_id:
                kind = c
        if kind < 0:
            counts[C_UNKNOWN] += 1
            i += total
            continue
        crc = int(buf[i + 10 + plen]) | (int(buf[i + 11 + plen]) << 8)
        if crc != crc_x25(buf, i + 1, i + 10 + plen, _CRC_EXTRA[kind]):
            counts[C_BAD_CRC] += 1
            i += 1
            continue
        if signing:
            verdict = check_frame(buf, i, total, key, streams) if incompat & 1 else -1
            if verdict != CHECK_OK:
                counts[C_UNSIGNED if verdict < 0 else C_BAD_SIGNATURE
                       if verdict == CHECK_BAD_SIGNATURE else C_REPLAY] += 1
                i += total
                continue
        if accept_sysid >= 0 and int(buf[i + 5]) != accept_sysid:
            counts[C_WRONG_SYSTEM] += 1
        elif plen > _FULL_LEN[kind]:
            counts[C_MALFORMED] += 1
        else:
            counts[C_OK] += 1
            spans[k, S_KIND], spans[k, S_START], spans[k, S_TOTAL] = kind, i, total
            spans[k, S_PLEN], spans[k, S_STATUS] = plen, ACCEPTED
            k += 1
        i += total
    return spans[:k]


@njit(cache=True)
def _byte(buf: Buffer, start: int, plen: int, off: int) -> int:
    """Payload byte ``off`` of the frame at ``start`` (zero beyond the received length)."""
    return int(buf[start + 10 + off]) if off < plen else 0


@njit(cache=True)
def _u32(buf: Buffer, start: int, plen: int, off: int) -> int:
    return (_byte(buf, start, plen, off) | (_byte(buf, start, plen, off + 1) << 8)
            | (_byte(buf, start, plen, off + 2) << 16) | (_byte(buf, start, plen, off + 3) << 24))


@njit(cache=True)
def _u64(buf: Buffer, start: int, plen: int, off: int) -> int:
    """A uint64 field as int64 (stamps above 2**63 come out negative: out of range)."""
    lo = _u32(buf, start, plen, off)
    hi = _u32(buf, start, plen, off + 4)
    return int(np.int64(np.uint64(lo) | (np.uint64(hi) << np.uint64(32))))


@njit(cache=True)
def _f32(buf: Buffer, start: int, plen: int, off: int,
         scratch: NDArray[np.uint32]) -> float:
    scratch[0] = _u32(buf, start, plen, off)
    return np.float64(scratch.view(np.float32)[0])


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


@njit(cache=True)
def sensors_ok(time_usec: int, radar_z_m: float, radar_vz_m_s: float, q_w: float, q_y: float,
               pitchspeed_rad_s: float, x_m: float, z_m: float, vx_m_s: float,
               vz_m_s: float) -> bool:
    """True if every value is finite and inside its physical range; the radar values (z, vz)
    may also be NaN (no return: a dropout), never inf. (Comparisons are False for NaN.)"""
    if not (0 <= time_usec <= MAX_STAMP_US):
        return False
    if radar_z_m == radar_z_m and not -MAX_ABS_HEIGHT_M <= radar_z_m <= MAX_ABS_HEIGHT_M:
        return False
    if radar_vz_m_s == radar_vz_m_s and not -MAX_ABS_SPEED_M_S <= radar_vz_m_s <= (
            MAX_ABS_SPEED_M_S):
        return False
    return (-1.0 <= q_w <= 1.0 and -1.0 <= q_y <= 1.0
            and -MAX_ABS_RATE_RAD_S <= pitchspeed_rad_s <= MAX_ABS_RATE_RAD_S
            and -MAX_ABS_POSITION_M <= x_m <= MAX_ABS_POSITION_M
            and -MAX_ABS_HEIGHT_M <= z_m <= MAX_ABS_HEIGHT_M
            and -MAX_ABS_SPEED_M_S <= vx_m_s <= MAX_ABS_SPEED_M_S
            and -MAX_ABS_SPEED_M_S <= vz_m_s <= MAX_ABS_SPEED_M_S
            and (q_w != 0.0 or q_y != 0.0))


SENSOR_NONE, SENSOR_OK, SENSOR_OUT_OF_RANGE = 0, 1, 2


@njit(cache=True)
def sensor_values(buf: Buffer, spans: NDArray[np.int64],
                  out: NDArray[np.float64]) -> int:
    """A sensor datagram's SensorWire fields into ``out`` (time_usec, radar_z, radar_vz, q_w,
    q_y, pitchspeed, x, z, vx, vz, reset_counter) from the last ODOMETRY and the last
    LOCAL_POSITION_NED among the ACCEPTED spans: SENSOR_OK, SENSOR_NONE (not both, or
    their stamps differ) or SENSOR_OUT_OF_RANGE."""
    scratch = np.empty(1, np.uint32)
    odom = lpos = -1
    for r in range(spans.shape[0]):
        if spans[r, S_STATUS] == ACCEPTED:
            if spans[r, S_KIND] == K_ODOM:
                odom = r
            elif spans[r, S_KIND] == K_LPOS:
                lpos = r
    if odom < 0 or lpos < 0:
        return SENSOR_NONE
    so, po = spans[odom, S_START], spans[odom, S_PLEN]
    sl, pl = spans[lpos, S_START], spans[lpos, S_PLEN]
    t_us = _u64(buf, so, po, 0)
    if t_us >= 0 and (t_us // 1000) & 0xFFFFFFFF != _u32(buf, sl, pl, 0):
        return SENSOR_NONE
    if t_us < 0 and _u32(buf, sl, pl, 0) != ((np.uint64(t_us) // np.uint64(1000))
                                             & np.uint64(0xFFFFFFFF)):
        return SENSOR_NONE
    vals = (_f32(buf, so, po, 16, scratch), _f32(buf, so, po, 44, scratch),
            _f32(buf, so, po, 20, scratch), _f32(buf, so, po, 28, scratch),
            _f32(buf, so, po, 52, scratch), _f32(buf, so, po, 8, scratch),
            _f32(buf, sl, pl, 12, scratch), _f32(buf, so, po, 36, scratch),
            _f32(buf, sl, pl, 24, scratch))
    out[0] = t_us
    for j in range(9):
        out[1 + j] = vals[j]
    out[10] = _byte(buf, so, po, 230)
    if not sensors_ok(t_us, vals[0], vals[1], vals[2], vals[3], vals[4], vals[5], vals[6],
                      vals[7], vals[8]):
        return SENSOR_OUT_OF_RANGE
    return SENSOR_OK


@njit(cache=True)
def actuator_values(buf: Buffer, spans: NDArray[np.int64],
                    out: NDArray[np.float64]) -> tuple[bool, int]:
    """The last HIL_ACTUATOR_CONTROLS among the ACCEPTED spans whose stamp is in range
    and whose controls are finite and within MAX_ABS_CONTROL, into ``out`` (time_usec,
    controls[0], controls[1]): (found, how many were out of range)."""
    scratch = np.empty(1, np.uint32)
    found, bad = False, 0
    for r in range(spans.shape[0]):
        if spans[r, S_STATUS] != ACCEPTED or spans[r, S_KIND] != K_HACT:
            continue
        s, p = spans[r, S_START], spans[r, S_PLEN]
        t_us = _u64(buf, s, p, 0)
        c0, c1 = _f32(buf, s, p, 16, scratch), _f32(buf, s, p, 20, scratch)
        if (0 <= t_us <= MAX_STAMP_US and -MAX_ABS_CONTROL <= c0 <= MAX_ABS_CONTROL
                and -MAX_ABS_CONTROL <= c1 <= MAX_ABS_CONTROL):
            out[0], out[1], out[2] = t_us, c0, c1
            found = True
        else:
            bad += 1
    return found, bad


@njit(cache=True)
def write_frame(out: NDArray[np.uint8], off: int, msg_id: int, crc_extra: int,
                payload: NDArray[np.uint8], seq: int, sysid: int, compid: int,
                signed: bool) -> int:
    """A MAVLink 2 frame around ``payload`` through its CRC, written into ``out`` at ``off``
    (trailing zero bytes of the payload truncated, at least one kept); ``signed`` sets
    incompat flag 0x01 (the caller appends the link id, timestamp and signature). Returns
    the offset after the frame."""
    n = payload.shape[0]
    while n > 1 and payload[n - 1] == 0:
        n -= 1
    out[off], out[off + 1], out[off + 2], out[off + 3] = STX, n, 1 if signed else 0, 0
    out[off + 4], out[off + 5], out[off + 6] = seq & 0xFF, sysid & 0xFF, compid & 0xFF
    out[off + 7], out[off + 8] = msg_id & 0xFF, (msg_id >> 8) & 0xFF
    out[off + 9] = (msg_id >> 16) & 0xFF
    out[off + 10:off + 10 + n] = payload[:n]
    crc = crc_x25(out, off + 1, off + 10 + n, crc_extra)
    out[off + 10 + n], out[off + 11 + n] = crc & 0xFF, crc >> 8
    return off + 12 + n


@njit(cache=True)
def frame_bytes(msg_id: int, crc_extra: int, payload: NDArray[np.uint8], seq: int,
                sysid: int, compid: int, signed: bool) -> NDArray[np.uint8]:
    """:func:`write_frame` into a new array of the frame's length."""
    out = np.empty(12 + payload.shape[0], np.uint8)
    return out[:write_frame(out, 0, msg_id, crc_extra, payload, seq, sysid, compid, signed)]


_NAN32_BITS = 0x7FC00000


@njit(cache=True)
def sensor_payloads(t_lo: int, t_hi: int, radar_z_m: float, radar_vz_m_s: float, q_w: float,
                    q_y: float, pitchspeed_rad_s: float, x_m: float, z_m: float, vx_m_s: float,
                    vz_m_s: float, session: int, frame_id: int, estimator_type: int
                    ) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """The ODOMETRY and LOCAL_POSITION_NED payloads (full length) of one frame (the stamp
    time_usec = t_lo + 2**32 t_hi, each half < 2**32): covariances "unknown" (first element
    NaN, the rest 0), quality 100 with a radar return, else 0."""
    odom = np.zeros(240, np.uint8)  # 233 used; a multiple of 8 for the views
    u = odom.view(np.uint32)
    u[0], u[1] = t_lo, t_hi
    f = odom.view(np.float32)
    f[2], f[3], f[4] = x_m, 0.0, radar_z_m
    f[5], f[6], f[7], f[8] = q_w, 0.0, q_y, 0.0
    f[9], f[10], f[11] = vx_m_s, 0.0, radar_vz_m_s
    f[12], f[13], f[14] = 0.0, pitchspeed_rad_s, 0.0
    u[15] = _NAN32_BITS  # pose_covariance[0]
    u[36] = _NAN32_BITS  # velocity_covariance[0]
    odom[228], odom[229], odom[230] = frame_id, frame_id, session & 0xFF
    odom[231] = estimator_type
    odom[232] = 100 if np.isfinite(radar_z_m) else 0
    lpos = np.zeros(28, np.uint8)
    lu = lpos.view(np.uint32)
    lu[0] = ((np.uint64(t_hi) << np.uint64(32) | np.uint64(t_lo)) // np.uint64(1000)
             ) & np.uint64(0xFFFFFFFF)
    lf = lpos.view(np.float32)
    lf[1], lf[2], lf[3], lf[4], lf[5], lf[6] = x_m, 0.0, z_m, vx_m_s, 0.0, vz_m_s
    return odom[:233], lpos


@njit(cache=True)
def actuator_payload(t_lo: int, t_hi: int, flags: int, throttle: float, elevator: float,
                     mode: int) -> NDArray[np.uint8]:
    """The HIL_ACTUATOR_CONTROLS payload (full length; the stamp in halves as
    :func:`sensor_payloads`): controls[0:2], the rest 0."""
    p = np.zeros(88, np.uint8)  # 81 used
    u = p.view(np.uint32)
    u[0], u[1], u[2], u[3] = t_lo, t_hi, flags & 0xFFFFFFFF, flags >> 32
    f = p.view(np.float32)
    f[4], f[5] = throttle, elevator
    p[80] = mode
    return p[:81]


DATAGRAM_BYTES = 512
"""Room for the largest datagram the encoders write (two signed sensor frames: 2 x 25 +
233 + 28)."""


@njit(cache=True)
def _sealed(out: NDArray[np.uint8], start: int, end: int, key: NDArray[np.uint8],
            sig: NDArray[np.int64]) -> int:
    """The end of the frame ``out[start:end]``, signed with ``sig``'s tail if ``key`` is."""
    if key.shape[0] != KEY_BYTES:
        return end
    return start + sign_frame(out, start, end - start, key, sig[0], sig[1])


@njit(cache=True)
def sensor_datagram(out: NDArray[np.uint8], t_lo: int, t_hi: int, radar_z_m: float,
                    radar_vz_m_s: float, q_w: float, q_y: float, pitchspeed_rad_s: float,
                    x_m: float, z_m: float, vx_m_s: float, vz_m_s: float, session: int,
                    frame_id: int, estimator_type: int, seq: int, sysid: int, compid: int,
                    key: NDArray[np.uint8], sig: NDArray[np.int64]) -> int:
    """ODOMETRY then LOCAL_POSITION_NED (sequence numbers seq, seq + 1) into ``out``; with a
    32-byte ``key`` both signed with the same tail (link id ``sig[0]``, timestamp ``sig[1]``
    after it is incremented by one). Returns the datagram's length."""
    signed = key.shape[0] == KEY_BYTES
    if signed:
        sig[1] += 1
    odom, lpos = sensor_payloads(t_lo, t_hi, radar_z_m, radar_vz_m_s, q_w, q_y,
                                 pitchspeed_rad_s, x_m, z_m, vx_m_s, vz_m_s, session, frame_id,
                                 estimator_type)
    a = write_frame(out, 0, KINDS[K_ODOM], _CRC_EXTRA[K_ODOM], odom, seq, sysid, compid,
                    signed)
    a = _sealed(out, 0, a, key, sig)
    b = write_frame(out, a, KINDS[K_LPOS], _CRC_EXTRA[K_LPOS], lpos, seq + 1, sysid, compid,
                    signed)
    return _sealed(out, a, b, key, sig)


@njit(cache=True)
def actuator_datagram(out: NDArray[np.uint8], t_lo: int, t_hi: int, flags: int,
                      throttle: float, elevator: float, mode: int, seq: int, sysid: int,
                      compid: int, key: NDArray[np.uint8], sig: NDArray[np.int64]) -> int:
    """HIL_ACTUATOR_CONTROLS into ``out`` (signed as :func:`sensor_datagram` signs): the
    datagram's length."""
    signed = key.shape[0] == KEY_BYTES
    if signed:
        sig[1] += 1
    payload = actuator_payload(t_lo, t_hi, flags, throttle, elevator, mode)
    n = write_frame(out, 0, KINDS[K_HACT], _CRC_EXTRA[K_HACT], payload, seq, sysid, compid,
                    signed)
    return _sealed(out, 0, n, key, sig)


@njit(cache=True)
def decode_sensor_bytes(data: Buffer, accept_sysid: int, key: NDArray[np.uint8],
                        streams: NDArray[np.int64]) -> tuple[
        int, float, float, float, float, float, float, float, float, float, float, float,
        int, int, int, int, int, int, int, int, int]:
    """A sensor datagram in one call (signing on iff ``key`` has 32 bytes: see
    :func:`scan_frames`): (verdict (SENSOR_*), the 11 values of :func:`sensor_values`, the
    9 counts C_*)."""
    counts = np.zeros(N_COUNTS, np.int64)
    spans = scan_frames(data, accept_sysid, counts, key, streams)
    v = np.full(11, np.nan)
    verdict = sensor_values(data, spans, v)
    return (verdict, v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10],
            counts[0], counts[1], counts[2], counts[3], counts[4], counts[5], counts[6],
            counts[7], counts[8])


@njit(cache=True)
def decode_actuator_bytes(data: Buffer, accept_sysid: int, key: NDArray[np.uint8],
                          streams: NDArray[np.int64]) -> tuple[
        bool, int, float, float, float, int, int, int, int, int, int, int, int, int]:
    """An actuator datagram in one call (signing as :func:`decode_sensor_bytes`): (found,
    out of range, time_usec, controls[0], controls[1], the 9 counts C_*)."""
    counts = np.zeros(N_COUNTS, np.int64)
    spans = scan_frames(data, accept_sysid, counts, key, streams)
    v = np.zeros(3)
    found, bad = actuator_values(data, spans, v)
    return (found, bad, v[0], v[1], v[2], counts[0], counts[1], counts[2], counts[3],
            counts[4], counts[5], counts[6], counts[7], counts[8])
