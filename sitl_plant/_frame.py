"""One lockstep frame of the plant, compiled: reply bytes in, next sensor datagram out (issue 14).

The plant's side of a two-process lockstep frame is one call, :func:`frame_step`: decode the
actuator reply (accepted only if it answers the frame in flight: :func:`accept_stamp`, the
rule's only copy), apply it, write the frame's truth row, check the end conditions, advance,
measure and encode the next frame's sensor datagram. The parts are compiled functions of
their own so that the loop's other cases and the Python wrappers
(:class:`sitl_plant.lockstep.PlantLockstep`) call the very same code: :func:`frame_first`
(frame 0: measure and encode), :func:`frame_finish` (a frame whose actuators are held: a
paced run's late frame), :func:`decode_reply` and :func:`encode_frame`.

No I/O: bytes and arrays in, bytes and arrays out. The maths is sitl_plant/_core.py's, the
rounding seaskim.wire's and the framing seaskim._codec's; the codec is called in exactly two
places, :func:`encode_frame` and :func:`decode_reply`.

Arguments::

    frame_step(core, data, ls, key, sig, streams, rows, out) -> status
    frame_finish(core, ls, key, sig, rows, out) -> status
    frame_first(core, ls, frame, key, sig, out) -> datagram length
    decode_reply(data, ls, key, streams) -> (accepted, thrust_n, elevator_rad)

- ``core``: the plant's ``_core.PlantCore`` (its arrays and random Generators);
- ``data``: one received datagram (bytes);
- ``ls`` (int64, ``L_SIZE``): the link state, indices ``L_*`` below: the frame in flight
  and its stamp, the flight's last frame, the MAVLink ids, the sequence number, the
  datagram's length, the rows filled and the link's counts (:func:`new_link_state`);
- ``key`` (uint8[32]), ``sig`` (int64[2]: link id, last timestamp), ``streams``
  (int64[S, 4]): plant-link signing (``wire.LinkSigning``'s arrays; an unsigned link
  passes ``_codec.NO_KEY``, ``NO_SIG``, ``NO_STREAMS``);
- ``rows`` (float64, (N, 18)): the truth-row block, :data:`TRUTH_COLUMNS`, filled at
  ``ls[L_ROW]`` (N = 0: no truth kept);
- ``out`` (uint8, ``_codec.DATAGRAM_BYTES``): the next sensor datagram, ``ls[L_LEN]`` bytes,
  its first frame ending at ``ls[L_SPLIT]``.

status: :data:`FRAME_STALE` (-1: the datagram answers no frame in flight; nothing stepped),
:data:`FRAME_NEXT` (0: the next datagram is in ``out``), 1 impact, 2 diverged, 3 envelope
stall (``_core.plant_status``), :data:`FRAME_END` (4: the flight's last frame is done), each
with :data:`ROWS_FULL` (8) added when ``rows`` became full (the caller writes it out and
sets ``ls[L_ROW] = 0``).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray
from pymavlink.dialects.v20 import common as mavlink

import seaskim._codec
import seaskim._kernels
import seaskim.envelope
import seaskim.wire
import sitl_plant._core
import sitl_plant.footprint
from seaskim import _codec
from seaskim._jit import cache_depends_on
from seaskim.wire import applied_values, sensor_values
from sitl_plant._core import (
    M_GAMMA,
    M_H_CAL,
    M_Q,
    M_RADAR_H,
    M_RADAR_HDOT,
    M_THETA,
    M_V,
    M_X,
    S_GAMMA,
    S_Q,
    S_THETA,
    S_V,
    S_X,
    T_D,
    T_ELEV,
    T_ETA,
    T_ETA_DOT,
    T_ETA_RADAR,
    T_H,
    T_H_CAL,
    T_LOAD,
    T_MASK,
    T_T,
    T_THRUST,
    PlantCore,
    plant_advance,
    plant_measure,
    plant_set_actuators,
    plant_status,
    plant_truth,
)

cache_depends_on(__file__, sitl_plant._core.__file__, seaskim._codec.__file__,
                 seaskim.wire.__file__, seaskim._kernels.__file__, seaskim.envelope.__file__,
                 sitl_plant.footprint.__file__)

TRUTH_COLUMNS = ("time_usec", "t_s", "h_m", "h_cal_m", "eta_m", "eta_dot_m_s", "d_m_s2",
                 "thrust_n", "elevator_rad", "theta_rad", "q_rad_s", "v_m_s", "alpha_rad",
                 "gamma_rad", "x_m", "eta_radar_m", "load_factor", "envelope_mask")
"""The plant_truth record's columns: the frame's stamp (us), the Truth fields of
``Plant.truth`` but eta_ddot, the state's theta, q, V, alpha = theta - gamma, gamma, x."""
N_TRUTH = len(TRUTH_COLUMNS)

# --- ls: the link state ---------------------------------------------------------------------
L_FRAME, L_STAMP, L_LAST, L_FRAME_US = 0, 1, 2, 3  # frame in flight, its stamp (us, -1 none)
L_SESSION, L_SEQ, L_SYSID, L_COMPID, L_ACCEPT_SYSID = 4, 5, 6, 7, 8
L_LEN, L_SPLIT = 10, 11  # the datagram in ``out``: its length, its first frame's end
L_ROW = 12  # rows of ``rows`` filled
L_FRAMES, L_STALE, L_OUT_OF_RANGE = 13, 14, 15  # replies accepted, stale, out of range
L_COUNTS = 16  # the codec's counts (``_codec.C_*`` order), N_COUNTS of them
L_SIZE = L_COUNTS + _codec.N_COUNTS

FRAME_STALE, FRAME_NEXT, FRAME_END = -1, 0, 4
FRAME_IMPACT, FRAME_DIVERGED, FRAME_STALLED = 1, 2, 3  # _core.plant_status
ROWS_FULL = 8


_LOCAL_FRD = mavlink.MAV_FRAME_LOCAL_FRD
_LIDAR = mavlink.MAV_ESTIMATOR_TYPE_LIDAR


def new_link_state(frame_us: int, session: int, sysid: int, compid: int,
                   accept_sysid: int) -> NDArray[np.int64]:
    """A fresh ``ls`` (no frame in flight; the flight's last frame unbounded)."""
    ls = np.zeros(L_SIZE, np.int64)
    ls[L_STAMP] = -1
    ls[L_LAST] = np.iinfo(np.int64).max
    ls[L_FRAME_US], ls[L_SESSION] = frame_us, session
    ls[L_SYSID], ls[L_COMPID], ls[L_ACCEPT_SYSID] = sysid, compid, accept_sysid
    return ls


@njit(cache=True)
def encode_frame(ls: NDArray[np.int64], m: NDArray[np.float64], key: NDArray[np.uint8],
                 sig: NDArray[np.int64], out: NDArray[np.uint8]) -> int:
    """The sensor datagram of the frame in flight from the measurement ``m`` (``M_*``) into
    ``out`` (the wire's rounding, then the codec: the only encode call); advances the
    sequence number by two and returns the length."""
    v = sensor_values(m[M_RADAR_H], m[M_RADAR_HDOT], m[M_X], m[M_H_CAL], m[M_V], m[M_GAMMA],
                      m[M_THETA], m[M_Q])
    stamp = ls[L_STAMP]
    b = _codec.sensor_datagram(out, stamp & 0xFFFFFFFF, stamp >> 32, v[0], v[1], v[2], v[3],
                               v[4], v[5], v[6], v[7], v[8], ls[L_SESSION], _LOCAL_FRD, _LIDAR,
                               ls[L_SEQ], ls[L_SYSID], ls[L_COMPID], key, sig)
    ls[L_SEQ] = (ls[L_SEQ] + 2) & 0xFF
    ls[L_LEN], ls[L_SPLIT] = b, frame_end(out, 0)
    return b


@njit(cache=True)
def frame_end(buf: NDArray[np.uint8], start: int) -> int:
    """The end of the MAVLink 2 frame at ``start`` (by its length byte and signed flag)."""
    return start + 12 + int(buf[start + 1]) + (13 if buf[start + 2] & 1 else 0)


@njit(cache=True)
def set_frame(ls: NDArray[np.int64], frame: int) -> None:
    """``frame`` is in flight: its stamp is ``frame`` periods."""
    ls[L_FRAME] = frame
    ls[L_STAMP] = frame * ls[L_FRAME_US]


@njit(cache=True)
def accept_stamp(ls: NDArray[np.int64], time_usec: int, throttle: float,
                 elevator: float) -> tuple[bool, float, float]:
    """The lockstep rule, once: a reply counts only if it answers the frame in flight (else
    it is counted stale); (accepted, thrust_n, elevator_rad)."""
    if time_usec != ls[L_STAMP]:
        ls[L_STALE] += 1
        return False, 0.0, 0.0
    ls[L_FRAMES] += 1
    thrust_n, elevator_rad = applied_values(throttle, elevator)
    return True, thrust_n, elevator_rad


@njit(cache=True)
def decode_reply(data: bytes, ls: NDArray[np.int64], key: NDArray[np.uint8],
                 streams: NDArray[np.int64]) -> tuple[bool, float, float]:
    """An actuator datagram (the codec: the only decode call, every drop counted in ``ls``)
    through :func:`accept_stamp`: (accepted, thrust_n, elevator_rad)."""
    r = _codec.decode_actuator_bytes(data, ls[L_ACCEPT_SYSID], key, streams)
    c = L_COUNTS
    ls[c], ls[c + 1], ls[c + 2], ls[c + 3] = (ls[c] + r[5], ls[c + 1] + r[6],
                                              ls[c + 2] + r[7], ls[c + 3] + r[8])
    ls[c + 4], ls[c + 5], ls[c + 6] = ls[c + 4] + r[9], ls[c + 5] + r[10], ls[c + 6] + r[11]
    ls[c + 7], ls[c + 8] = ls[c + 7] + r[12], ls[c + 8] + r[13]  # bad signature, replay
    ls[L_OUT_OF_RANGE] += r[1]
    if not r[0]:
        return False, 0.0, 0.0
    return accept_stamp(ls, int(r[2]), r[3], r[4])


@njit(cache=True)
def truth_row(core: PlantCore, ls: NDArray[np.int64], row: NDArray[np.float64]) -> None:
    """The frame in flight's :data:`TRUTH_COLUMNS` into ``row``."""
    t = core.out_t
    st = core.state
    plant_truth(core.P, st, t)
    row[0] = ls[L_STAMP]
    row[1], row[2], row[3], row[4], row[5] = t[T_T], t[T_H], t[T_H_CAL], t[T_ETA], t[T_ETA_DOT]
    row[6], row[7], row[8] = t[T_D], t[T_THRUST], t[T_ELEV]
    theta, gamma = st[S_THETA], st[S_GAMMA]
    row[9], row[10], row[11], row[12], row[13] = theta, st[S_Q], st[S_V], theta - gamma, gamma
    row[14], row[15], row[16], row[17] = st[S_X], t[T_ETA_RADAR], t[T_LOAD], t[T_MASK]


@njit(cache=True)
def frame_first(core: PlantCore, ls: NDArray[np.int64], frame: int, key: NDArray[np.uint8],
                sig: NDArray[np.int64], out: NDArray[np.uint8]) -> int:
    """``frame`` goes in flight: measure, and (unsigned) encode its datagram; the length."""
    set_frame(ls, frame)
    plant_measure(core.P, core.state, core.rng_sensors, core.rng_ins, core.out_m)
    return encode_frame(ls, core.out_m, key, sig, out)


@njit(cache=True)
def frame_finish(core: PlantCore, ls: NDArray[np.int64], key: NDArray[np.uint8],
                 sig: NDArray[np.int64], rows: NDArray[np.float64],
                 out: NDArray[np.uint8]) -> int:
    """The frame in flight with its actuators set (or held): its truth row, the end checks,
    then (flying, not the last frame) advance and :func:`frame_first` the next; the status."""
    full = 0
    if rows.shape[0] > 0:
        i = ls[L_ROW]
        if i >= rows.shape[0]:  # the caller did not write the full block out
            raise IndexError("truth-row block full (write it out, then ls[L_ROW] = 0)")
        truth_row(core, ls, rows[i])
        ls[L_ROW] = i + 1
        if i + 1 == rows.shape[0]:
            full = ROWS_FULL
    status = plant_status(core.P, core.state)
    if status != 0:
        return status + full
    if ls[L_FRAME] >= ls[L_LAST]:
        return FRAME_END + full
    plant_advance(core.P, core.state, core.waves, core.airy, core.fixed, core.rng_ins)
    frame_first(core, ls, ls[L_FRAME] + 1, key, sig, out)
    return FRAME_NEXT + full


@njit(cache=True)
def frame_step(core: PlantCore, data: bytes, ls: NDArray[np.int64], key: NDArray[np.uint8],
               sig: NDArray[np.int64], streams: NDArray[np.int64], rows: NDArray[np.float64],
               out: NDArray[np.uint8]) -> int:
    """One lockstep frame from the reply ``data`` (see module doc): :data:`FRAME_STALE`
    unless it answers the frame in flight, else apply it and :func:`frame_finish`."""
    ok, thrust_n, elevator_rad = decode_reply(data, ls, key, streams)
    if not ok:
        return FRAME_STALE
    plant_set_actuators(core.P, core.state, thrust_n, elevator_rad)
    return frame_finish(core, ls, key, sig, rows, out)
