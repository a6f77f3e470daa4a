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
from sitl_plant.plant import Measurement


@dataclass
class PlantLinkStats:
    frames: int = 0
    retransmits: int = 0
    stale_replies: int = 0
    late_frames: int = 0  # paced mode: frames advanced with held actuators
    exchange_s_total: float = 0.0  # wall time from a frame's first send to its reply
    counters: wire.LinkCounters = field(default_factory=wire.LinkCounters)


_COUNTS = wire._COUNTER_FIELDS  # the order of _codec's C_* slots (as in ls[L_COUNTS:])
assert len(_COUNTS) == _codec.N_COUNTS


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
        """The compiled functions' link state (sitl_plant/_frame.py, ``L_*``)."""
        self.key, self.sig, self.streams = (
            (signing.key, signing.sig, signing.streams) if signing is not None
            else (_codec.NO_KEY, _codec.NO_SIG, _codec.NO_STREAMS))
        """The signing arrays the compiled codec takes (``wire.LinkSigning``'s)."""
        self.out = np.zeros(_codec.DATAGRAM_BYTES, np.uint8)
        """The compiled encoder's datagram buffer."""
        self._stats = PlantLinkStats()
        self.datagram = b""

    @property
    def stamp_us(self) -> int:
        """The stamp of the frame in flight (-1 before the first offer)."""
        return int(self.state[_frame.L_STAMP])

    @stamp_us.setter
    def stamp_us(self, value: int) -> None:
        self.state[_frame.L_STAMP] = value

    @property
    def stats(self) -> PlantLinkStats:
        """The link's statistics (the counts the compiled functions keep, brought up to date
        on each read; the process loop's own fields are kept here)."""
        ls, s = self.state, self._stats
        s.frames, s.stale_replies = int(ls[_frame.L_FRAMES]), int(ls[_frame.L_STALE])
        c = s.counters
        for i, name in enumerate(_COUNTS):
            setattr(c, name, int(ls[_frame.L_COUNTS + i]))
        c.out_of_range = int(ls[_frame.L_OUT_OF_RANGE])
        return s

    def offer(self, frame: int, m: Measurement) -> bytes:
        """The sensor datagram for ``frame`` (kept for retransmission)."""
        _frame.set_frame(self.state, frame)
        n = _frame.encode_frame(self.state, np.asarray(m, np.float64), self.key, self.sig,
                                self.out)
        self.datagram = self.out[:n].tobytes()
        return self.datagram

    def accept(self, data: bytes) -> tuple[float, float] | None:
        """(thrust_n, elevator_rad) if ``data`` answers the frame in flight, else None."""
        ok, thrust_n, elevator_rad = _frame.decode_reply(data, self.state, self.key,
                                                         self.streams)
        return (thrust_n, elevator_rad) if ok else None
