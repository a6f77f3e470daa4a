"""MAVLink telemetry log (.tlog) writer: 8-byte big-endian epoch microseconds + raw frame.

pymavlink's ``mavlogdump.py`` reads such files. Buffered and flushed at least every
``flush_every_s`` of wall time, so a crash keeps all but the last fraction of a second.
"""

from __future__ import annotations

import struct
import time
from pathlib import Path

from seaskim.records import FlushingFile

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
        self._file = FlushingFile(path, flush_every_s, min_chunks=512)
        self.messages = 0

    def write_datagram(self, datagram: bytes, t_us: int | None = None) -> None:
        """Log every frame of a datagram with one timestamp (now, unless given)."""
        self.write_frames(datagram, -1, t_us)

    def write_frames(self, datagram: bytes, split: int, t_us: int | None = None) -> None:
        """:meth:`write_datagram` for a datagram whose frames the caller knows: two whole
        frames, the first ending at ``split`` (an encoder's own output), or ``split`` < 0:
        cut by the frames' lengths (one chunk for a one-frame datagram, the lockstep reply)."""
        ts = _TS.pack(t_us if t_us is not None else time.time_ns() // 1000)
        if split > 0:
            self._file.write(b"".join((ts, datagram[:split], ts, datagram[split:])), 2)
            self.messages += 2
            return
        if len(datagram) >= 12 and datagram[0] == 0xFD and len(datagram) == (
                12 + datagram[1] + (13 if datagram[2] & 1 else 0)):
            self._file.write(ts + datagram)
            self.messages += 1
            return
        for fr in split_frames(datagram):
            self._file.write(ts + fr)
            self.messages += 1

    def flush(self) -> None:
        self._file.flush()

    def close(self) -> None:
        self._file.close()
