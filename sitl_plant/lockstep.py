"""Plant side of the lockstep exchange, without sockets (style rule 2).

The plant offers frame k's sensor datagram and accepts only the actuator reply stamped with
frame k's time; replies for other stamps (duplicates, late retransmits, strays) are counted
and ignored, so no frame is stepped twice. The encoding, decoding and that rule are the
compiled functions of sitl_plant/_frame.py (which the process loop calls in one call per
frame); these methods wrap them on the same link state :attr:`PlantLockstep.state`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from seaskim import _codec, wire
from sitl_plant import _frame
from sitl_plant.readings import MEASUREMENT, Measurement


@dataclass
class PlantLinkStats:
    frames: int = 0
    retransmits: int = 0
    stale_replies: int = 0
    late_frames: int = 0  # paced mode: frames advanced with held actuators
    exchange_s_total: float = 0.0  # wall time from a frame's first send to its reply
    counters: wire.LinkCounters = field(default_factory=wire.LinkCounters)


_COUNTS = wire._COUNTER_FIELDS  # the codec's counts (``ls[0].counts``'s fields)


class PlantLockstep:
    """Builds sensor datagrams and matches actuator replies to the frame in flight."""

    def __init__(self, frame_us: int, sysid: int, compid: int, autopilot_sysid: int,
                 session: int = 1, signing: wire.LinkSigning | None = None) -> None:
        self.frame_us = frame_us
        self.signing = signing  # plant-link signing: sign what is sent, accept only signed
        self.session = session
        self.sysid, self.compid = sysid, compid
        self.autopilot_sysid = autopilot_sysid
        self.state = _frame.new_link_state(frame_us, session, sysid, compid, autopilot_sysid)
        """The compiled functions' link state (a 1-element ``_frame.LINK`` record array)."""
        self.key, self.sig, self.streams = (
            (signing.key, signing.sig, signing.streams) if signing is not None
            else (_codec.NO_KEY, _codec.NO_SIG, _codec.NO_STREAMS))
        """The signing arrays the compiled codec takes (``wire.LinkSigning``'s)."""
        self.out = np.zeros(_codec.DATAGRAM_BYTES, np.uint8)
        """The compiled encoder's datagram buffer."""
        self._m = np.zeros(1, MEASUREMENT)  # offer's measurement record
        self._stats = PlantLinkStats()
        self.datagram = b""

    @property
    def stamp_us(self) -> int:
        """The stamp of the frame in flight (-1 before the first offer)."""
        return int(self.state[0]["stamp_us"])

    @stamp_us.setter
    def stamp_us(self, value: int) -> None:
        self.state[0]["stamp_us"] = value

    @property
    def stats(self) -> PlantLinkStats:
        """The link's statistics (the counts the compiled functions keep, brought up to date
        on each read; the process loop's own fields are kept here)."""
        link, s = self.state[0], self._stats
        s.frames, s.stale_replies = int(link["frames"]), int(link["stale"])
        c, counts = s.counters, link["counts"]
        for name in _COUNTS:
            setattr(c, name, int(counts[name]))
        c.out_of_range = int(link["out_of_range"])
        return s

    def offer(self, frame: int, m: Measurement) -> bytes:
        """The sensor datagram for ``frame`` (kept for retransmission)."""
        _frame.set_frame(self.state, frame)
        self._m[0] = m
        n = _frame.encode_frame(self.state, self._m, self.key, self.sig, self.out)
        self.datagram = self.out[:n].tobytes()
        return self.datagram

    def accept(self, data: bytes) -> tuple[float, float] | None:
        """(thrust_n, elevator_rad) if ``data`` answers the frame in flight, else None."""
        ok, thrust_n, elevator_rad = _frame.decode_reply(data, self.state, self.key,
                                                         self.streams)
        return (thrust_n, elevator_rad) if ok else None
