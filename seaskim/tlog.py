"""MAVLink telemetry log (.tlog) writer: 8-byte big-endian epoch microseconds + raw frame.

pymavlink's ``mavlogdump.py`` reads such files. Buffered and flushed at least every
``flush_every_s`` of wall time, so a crash keeps all but the last fraction of a second.
"""

from __future__ import annotations

import struct
import time
from pathlib import Path

_TS = struct.Struct(">Q")


def split_frames(datagram: bytes) -> list[bytes]:
    """Cut a datagram into whole MAVLink 1/2 frames by their length fields (no CRC check)."""
    out, i, n = [], 0, len(datagram)
    while i + 8 <= n:
        stx = datagram[i]
        if stx == 0xFD:
            total = 12 + datagram[i + 1] + (13 if datagram[i + 2] & 1 else 0)
        elif stx == 0xFE:
            total = 8 + datagram[i + 1]
        else:
            break
        if i + total > n:
            break
        out.append(datagram[i:i + total])
        i += total
    return out


class TlogWriter:
    def __init__(self, path: Path, flush_every_s: float = 0.5) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(path, "wb")  # noqa: SIM115 - closed in close()
        self._buf: list[bytes] = []
        self._flush_every_s = flush_every_s
        self._last = time.monotonic()
        self.messages = 0

    def write_datagram(self, datagram: bytes, t_us: int | None = None) -> None:
        """Log every frame of a datagram with one timestamp (now, unless given)."""
        ts = _TS.pack(t_us if t_us is not None else time.time_ns() // 1000)
        for fr in split_frames(datagram):
            self._buf.append(ts)
            self._buf.append(fr)
            self.messages += 1
        if len(self._buf) > 512 and time.monotonic() - self._last >= self._flush_every_s:
            self.flush()

    def flush(self) -> None:
        if self._buf:
            self._f.write(b"".join(self._buf))
            self._buf.clear()
        self._f.flush()
        self._last = time.monotonic()

    def close(self) -> None:
        if not self._f.closed:
            self.flush()
            self._f.close()
