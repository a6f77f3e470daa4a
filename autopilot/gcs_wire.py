"""Pieces of the GCS link's codec, without sockets: the signature check that records a
stream's timestamp only once verified (:class:`SigningMAVLink`), the frame sink pymavlink
packs into (:class:`Sink`) and the link's counters (:class:`GcsCounters`)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from autopilot.gnss import GnssFix


class SigningMAVLink(mavlink.MAVLink):
    """pymavlink's MAVLink with one change to signature checking: a packet's timestamp is
    recorded for its stream only once its signature is verified. Upstream records it first,
    so a forged packet with a far-future timestamp would make the genuine ground station's
    next packets look like replays (a denial of service)."""

    def check_signature(self, msgbuf: bytearray, srcSystem: int, srcComponent: int) -> bool:
        streams = self.signing.stream_timestamps
        link_id = msgbuf[-13]
        key = (link_id, srcSystem, srcComponent)
        before = streams.get(key)
        ok = bool(super().check_signature(msgbuf, srcSystem, srcComponent))
        if not ok:
            if before is None:
                streams.pop(key, None)
            else:
                streams[key] = before
        return ok


class Sink:
    """File-like object pymavlink writes packed frames into."""

    def __init__(self) -> None:
        self.out: list[bytes] = []

    def write(self, data: bytes) -> None:
        self.out.append(bytes(data))


@dataclass
class GcsCounters:
    received: int = 0
    bad_data: int = 0
    bad_signature: int = 0
    unsigned_rejected: int = 0
    wrong_target: int = 0
    commands: int = 0
    commands_accepted: int = 0
    commands_refused: int = 0
    handler_errors: int = 0  # a handler raised: answered FAILED/DENIED, the vehicle flies on
    telemetry_errors: int = 0  # a stream message that could not be built or packed (skipped)
    by_reason: dict[str, int] = field(default_factory=dict)

    def drop(self, reason: str) -> None:
        self.by_reason[reason] = self.by_reason.get(reason, 0) + 1


# ---- MAVLink field units (the GCS link's telemetry) ---------------------------------
def gps_raw_int(time_usec: int, f: GnssFix) -> Any:
    """GPS_RAW_INT from a gnss.GnssFix (degE7, mm MSL, HDOP x 100, cm/s, cdeg, mm, degE5)."""
    cog = int(round(math.degrees(f.course_rad) * 100)) % 36000
    return mavlink.MAVLink_gps_raw_int_message(
        time_usec, mavlink.GPS_FIX_TYPE_3D_FIX, deg_e7(f.lat_deg), deg_e7(f.lon_deg),
        mm(f.alt_msl_m), int(round(f.hdop * 100)), int(round(f.vdop * 100)),
        max(0, min(0xFFFF - 1, int(round(f.ground_speed_m_s * 100)))), cog, f.satellites,
        mm(f.alt_msl_m),  # alt_ellipsoid: no geoid model, the same as MSL
        int(f.h_acc_m * 1000), int(f.v_acc_m * 1000), int(f.vel_acc_m_s * 1000), 0,
        0)  # hdg_acc 0 (unknown); yaw 0: this receiver gives no yaw


def deg_e7(deg: float) -> int:
    """Degrees as MAVLink's degE7 integers."""
    return int(round(deg * 1e7))


def param_id(raw: Any) -> str:
    """A PARAM_* message's id field as text (up to its first NUL)."""
    if isinstance(raw, bytes):
        raw = raw.decode(errors="replace")
    return str(raw).split("\x00", 1)[0]


def mm(x_m: float) -> int:
    """Metres as whole millimetres (0 for a value that is not finite)."""
    return int(round(x_m * 1000)) if math.isfinite(x_m) else 0


def cm_per_s(x_m_s: float) -> int:
    """m/s as int16 cm/s, clamped (0 for a value that is not finite)."""
    return max(-32768, min(32767, int(round(x_m_s * 100)))) if math.isfinite(x_m_s) else 0


def signing_timestamp_now() -> int:
    """MAVLink signing time: 10 us units since 2015-01-01."""
    return int((time.time() - 1420070400) * 100_000)
