"""The forward-looking sensor's message on the plant link (issue 23; docs/protocol.md,
"Preview scan"): MAVLink common's DEBUG_FLOAT_ARRAY (id 350), one per scan, in a datagram of
its own sent just after the sensor datagram of the frame it was taken at.

    time_usec  the frame's stamp (us), as the sensor datagram's
    name       "PREVIEW"
    array_id   the scan's number (0, 1, ...; wraps at 65536)
    data[0]    the first sample's along-track range ahead of the aircraft (m)
    data[1]    the spacing of the samples (m)
    data[2..]  the samples: the surface's height relative to the sensor (m, up: negative),
               NaN for no return; the count is the scan's (the rest of the 58 floats NaN)

No sockets: bytes in, values out (style rule 2). The decode refuses (returns None and counts)
a frame that is not a PREVIEW array, has a bad CRC or signature, a non-finite or
out-of-range first range or spacing; a sample that is infinite or beyond +-2000 m is
treated as no return and counted. The in-process runner rounds the values with
:func:`wire_values` (float32, as the message carries them) and checks them with
:func:`checked`, the decoder's own rules.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from pymavlink.dialects.v20 import common as mavlink

NAME = "PREVIEW"
N_FLOATS = 58
MAX_SAMPLES = N_FLOATS - 2
RANGE_LIMIT_M = 2000.0
"""Largest first range, spacing x count and |sample| accepted (m)."""
PREVIEW_LINK_ID = 2
"""The signing link id of the preview stream (the sensor datagrams' is another)."""


@dataclass
class PreviewCounters:
    """What the decoder refused or repaired."""

    scans: int = 0
    refused: int = 0  # not decodable, bad CRC or signature, bad range or spacing
    bad_samples: int = 0  # infinite or out of range: read as no return
    unused: int = 0  # decoded, but its frame was never stepped (replaced, or gone by)


def wire_values(range_min_m: float, spacing_m: float, heights_m: NDArray[np.float64]
                ) -> tuple[float, float, NDArray[np.float64]]:
    """The values as the message carries them (float32) back in float64."""
    return (float(np.float32(range_min_m)), float(np.float32(spacing_m)),
            heights_m.astype(np.float32).astype(np.float64))


def checked(range_min_m: float, spacing_m: float, heights_m: NDArray[np.float64]
            ) -> tuple[bool, int]:
    """(accepted, samples read as no return) under the decoder's rules (module doc); the
    bad samples of an accepted scan are set to NaN in place."""
    n = heights_m.shape[0]
    if not (math.isfinite(range_min_m) and math.isfinite(spacing_m)) or n < 2 or not (
            0.0 <= range_min_m <= RANGE_LIMIT_M and 0.0 < spacing_m
            and range_min_m + spacing_m * (n - 1) <= RANGE_LIMIT_M):
        return False, 0
    bad = ~np.isnan(heights_m) & ~(np.abs(heights_m) <= RANGE_LIMIT_M)
    n_bad = int(bad.sum())
    if n_bad:
        heights_m[bad] = math.nan
    return True, n_bad


class PreviewCodec:
    """Encodes and decodes PREVIEW frames (signed with ``key`` when given)."""

    def __init__(self, sysid: int, compid: int, key: bytes | None = None,
                 accept_sysid: int | None = None) -> None:
        self._mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self._mav.robust_parsing = True
        if key is not None:
            self._mav.signing.secret_key = key
            self._mav.signing.link_id = PREVIEW_LINK_ID
            self._mav.signing.sign_outgoing = True
            self._mav.signing.timestamp = 1
        self._accept = accept_sysid
        self.counters = PreviewCounters()

    def encode(self, time_usec: int, array_id: int, range_min_m: float, spacing_m: float,
               heights_m: NDArray[np.float64]) -> bytes:
        """One frame (module doc)."""
        n = heights_m.shape[0]
        if n > MAX_SAMPLES:
            raise ValueError(f"at most {MAX_SAMPLES} samples a scan, got {n}")
        data = [math.nan] * N_FLOATS
        data[0], data[1] = range_min_m, spacing_m
        data[2:2 + n] = heights_m.tolist()
        msg = mavlink.MAVLink_debug_float_array_message(time_usec, NAME.encode(),
                                                        array_id & 0xFFFF, data)
        return bytes(msg.pack(self._mav))

    @staticmethod
    def is_preview(data: bytes) -> bool:
        """Whether a datagram's first frame is a DEBUG_FLOAT_ARRAY (cheap: the id bytes)."""
        return (len(data) > 12 and data[0] == 0xFD and data[7] == 0x5E and data[8] == 0x01
                and data[9] == 0)

    def decode(self, data: bytes, n_samples: int | None = None
               ) -> tuple[int, float, float, NDArray[np.float64]] | None:
        """(time_usec, first range, spacing, samples) of a PREVIEW frame, or None (counted).

        The samples are the data after the spacing up to the last that is not NaN, or
        ``n_samples`` of them when given."""
        try:
            msgs = self._mav.parse_buffer(data)
        except Exception:  # pymavlink's MAVError and struct errors on garbage
            msgs = None
        msg = msgs[0] if msgs else None
        if msg is None or msg.get_msgId() != mavlink.MAVLINK_MSG_ID_DEBUG_FLOAT_ARRAY or (
                self._accept is not None and msg.get_srcSystem() != self._accept):
            self.counters.refused += 1
            return None
        name = msg.name.decode("ascii", "replace") if isinstance(msg.name, bytes) else msg.name
        if name.rstrip("\x00") != NAME:
            self.counters.refused += 1
            return None
        values = np.asarray(msg.data, np.float64)
        body = values[2:]
        if n_samples is None:
            finite = np.flatnonzero(~np.isnan(body))
            n_samples = int(finite[-1]) + 1 if finite.size else 0
        heights = body[:n_samples].copy()
        ok, n_bad = checked(float(values[0]), float(values[1]), heights)
        if not ok:
            self.counters.refused += 1
            return None
        self.counters.scans += 1
        self.counters.bad_samples += n_bad
        return int(msg.time_usec), float(values[0]), float(values[1]), heights
