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


_COUNTS = ("frames_ok", "bad_crc", "malformed", "unknown_msg", "wrong_system", "empty",
           "unsigned")  # the order of _codec's C_* slots (as in ls[L_COUNTS:])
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
        self.state = _frame.new_link_state(frame_us, session, sysid, compid, autopilot_sysid,
                                           signing is not None)
        """The compiled functions' link state (sitl_plant/_frame.py, ``L_*``)."""
        # plant-link signing for the compiled codec (unsigned placeholders meanwhile)
        self.key, self.sig, self.streams = _frame.NO_KEY, _frame.NO_SIG, _frame.NO_STREAMS
        self.out = np.zeros(_codec.DATAGRAM_BYTES, np.uint8)
        """The compiled encoder's datagram buffer."""
        self._stats = PlantLinkStats()
        self._seq = 0  # signed link (the Python codec)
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
        c.bad_signature, c.replay = int(ls[_frame.L_BAD_SIGNATURE]), int(ls[_frame.L_REPLAY])
        return s

    def offer(self, frame: int, m: Measurement) -> bytes:
        """The sensor datagram for ``frame`` (kept for retransmission)."""
        _frame.set_frame(self.state, frame)
        if self.signing is not None:
            return self._offer_signed(m)
        n = _frame.encode_frame(self.state, np.asarray(m, np.float64), self.key, self.sig,
                                self.out)
        self.datagram = self.out[:n].tobytes()
        return self.datagram

    def accept(self, data: bytes) -> tuple[float, float] | None:
        """(thrust_n, elevator_rad) if ``data`` answers the frame in flight, else None."""
        if self.signing is not None:
            return self._accept_signed(data)
        ok, thrust_n, elevator_rad = _frame.decode_reply(data, self.state, self.key,
                                                         self.streams)
        return (thrust_n, elevator_rad) if ok else None

    # --- signed link: the Python signing codec, until the compiled codec signs -------------
    def _offer_signed(self, m: Measurement) -> bytes:
        w = wire.sensor_wire(self.stamp_us, m.radar_h_m, m.radar_hdot_m_s, m.x_m, m.h_cal_m,
                             m.v_m_s, m.gamma_rad, m.theta_rad, m.q_rad_s)
        self.datagram = wire.encode_sensors(w._replace(session=self.session), self._seq,
                                            self.sysid, self.compid, self.signing)
        self._seq = (self._seq + 2) & 0xFF
        return self.datagram

    def _accept_signed(self, data: bytes) -> tuple[float, float] | None:
        counters = wire.LinkCounters()
        reply = wire.decode_actuator_datagram(data, counters, self.autopilot_sysid,
                                              self.signing)
        ls = self.state
        for i, name in enumerate(_COUNTS):
            ls[_frame.L_COUNTS + i] += getattr(counters, name)
        ls[_frame.L_OUT_OF_RANGE] += counters.out_of_range
        ls[_frame.L_BAD_SIGNATURE] += counters.bad_signature
        ls[_frame.L_REPLAY] += counters.replay
        if reply is None:
            return None
        ok, thrust_n, elevator_rad = _frame.accept_stamp(ls, reply.time_usec, reply.throttle,
                                                         reply.elevator)
        return (thrust_n, elevator_rad) if ok else None
