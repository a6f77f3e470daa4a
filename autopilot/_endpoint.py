"""The autopilot's side of one lockstep frame, compiled: bytes in, reply bytes out.

One call per sensor datagram, :func:`on_frame` (``PlantLinkEndpoint.on_datagram`` makes it):

- :func:`decode_sensors_into`: the datagram's 11 wire values into an array (the plant-link
  codec's scanner and field reader, ``seaskim._codec``, signatures checked), every drop
  counted;
- :func:`lockstep_rule`: the lockstep rules, their only copy: a new stamp is stepped once,
  the same stamp again is a duplicate (the cached reply), a slightly older one a late copy
  (dropped), a new session or a stamp far in the past a new simulation (the vehicle resets);
- :func:`step_reply`: the wire values decoded to SI (``seaskim.wire.decoded_values``), the
  reference (``autopilot.reference.reference_at``), one control step
  (``autopilot.laws._core.control_step``), the controls rounded as the wire carries them
  (``seaskim.wire.actuator_values``), the HIL_ACTUATOR_CONTROLS reply framed (and signed:
  ``seaskim._codec.actuator_datagram``) and the step's debug record row filled.

:func:`on_frame` steps only when nothing in Python has to come first; otherwise it returns
the rule's verdict and the caller resets the vehicle (a new simulation) or runs the
mission's update, then calls :func:`step_reply` itself.

Nothing here is a second copy: each step of the way is the one compiled function the
in-process runner and the Python wrappers call too. Why compiled: in Python the same chain
(a SensorWire and DecodedSensors tuple, the Command and Debug tuples, an ActuatorWire, the
record tuple, the signatures in hashlib) cost 45 us a signed frame on a 2-core machine
against 6.8 us now, most of the exchange (docs/benchmarks.md, "The lockstep, one compiled
call per side").
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

import seaskim._kernels
from autopilot.laws import _core as ctrl
from autopilot.laws._shared import Rec
from autopilot.reference import reference_at
from seaskim import _codec
from seaskim._jit import cache_depends_on
from seaskim.wire import _LOCKSTEP, _MODE_HIL, actuator_values, decoded_values

cache_depends_on(__file__, *ctrl.DEPENDENCIES, seaskim._kernels.__file__, _codec.__file__,
                 *(f.py_func.__code__.co_filename for f in (reference_at, decoded_values)))

N_VALUES = 11
"""The wire values of a sensor datagram (``_codec.sensor_values``' order)."""
N_DECODED = 9
"""``wire.DecodedSensors``' fields."""
C_OUT_OF_RANGE = _codec.N_COUNTS
"""The count after the codec's C_* ones in :func:`decode_sensors_into`: values out of range."""
N_COUNTS = _codec.N_COUNTS + 1
ENDPOINT = np.dtype([
    ("last_us", np.int64),  # last stamp stepped (-1: none)
    ("session", np.int64),  # the plant's session id of the last frame (-1: none)
    ("frame_us", np.int64),  # frame period
    ("stale_us", np.int64),  # the late-copy window
    ("seq", np.int64),  # the reply's sequence number
    ("len", np.int64),  # the length of the reply in the buffer
    ("steps", np.int64), ("duplicates", np.int64), ("resets", np.int64),  # counts
    ("stale", np.int64), ("gaps", np.int64)])
"""The endpoint's state: what the lockstep rules remember and count (one-element array)."""


def new_endpoint(frame_us: int, stale_us: int) -> NDArray[np.void]:
    """A fresh endpoint state: nothing stepped yet."""
    ep = np.zeros(1, ENDPOINT)
    ep["last_us"] = ep["session"] = -1
    ep["frame_us"], ep["stale_us"] = frame_us, stale_us
    return ep


ACT_DROP, ACT_DUPLICATE, ACT_STALE, ACT_STEP, ACT_RESET, ACT_STEPPED = range(6)
"""What :func:`on_frame` did or asks for: nothing to answer (dropped), answer the cached
reply, a late copy (no answer), step (the caller's), reset then step (the caller's), stepped
(the reply in the buffer)."""

DEBUG_HEAD_COLUMNS: tuple[str, ...] = (
    "time_usec", "h_meas_m", "hdot_meas_m_s", "h_d_m", "hdot_d_m_s", "theta_d_rad", "e_h_m",
    "e_2u_m_s", "e_th_rad", "e_2d_rad_s", "d_hat_m_s2", "ndo_gain", "lyap_ctrl",
    "thrust_cmd_n", "elevator_cmd_rad", "thrust_unsat_n", "elevator_unsat_rad", "radar_valid",
    "height_mode", "eta_est_m", "eta_mean_m", "hs_est_m", "failsafe", "radar_healthy")
"""The debug record's columns before the law fields (``vehicle.DEBUG_COLUMNS`` starts with
these): the frame's stamp (us) and radar values, the controller's, then the step's radar
validity (1/0), HGT_MODE flown, the sea estimator's eta, mean surface and Hs, the failsafes
active (bits) and whether the radar sample was used (1/0)."""
DEBUG_HEAD = np.dtype([(name, np.float64) for name in DEBUG_HEAD_COLUMNS])
N_ROW_HEAD = len(DEBUG_HEAD_COLUMNS)


@njit(cache=True)
def decode_sensors_into(data: bytes, accept_sysid: int, key: NDArray[np.uint8],
                        streams: NDArray[np.int64], counts: NDArray[np.int64],
                        values: NDArray[np.float64]) -> tuple[int, int, int, int]:
    """A datagram's wire values into ``values`` (``_codec.sensor_values``; signed frames
    checked with ``key`` and ``streams`` when ``key`` is a key, ``_codec.scan_frames``), its
    counts added to ``counts`` (C_* order, then out of range): (the verdict (SENSOR_*), the
    stamp (us), the session, how many drops were counted)."""
    before = counts.sum() - counts[_codec.C_OK]
    spans = _codec.scan_frames(data, accept_sysid, counts, key, streams)
    verdict = _codec.sensor_values(data, spans, values)
    if verdict == _codec.SENSOR_OUT_OF_RANGE:
        counts[C_OUT_OF_RANGE] += 1
    dropped = counts.sum() - counts[_codec.C_OK] - before
    if verdict != _codec.SENSOR_OK:
        return verdict, -1, -1, dropped
    return verdict, int(values[0]), int(values[10]), dropped


@njit(cache=True)
def lockstep_rule(state: NDArray[np.void], stamp: int, session: int) -> int:
    """A decoded frame's ``stamp`` and ``session`` against the endpoint's state (an
    :data:`ENDPOINT` array; see module doc): ACT_DUPLICATE, ACT_STALE, ACT_STEP or ACT_RESET,
    each counted."""
    ep = state[0]
    reset = False
    if session != ep.session and ep.last_us >= 0:
        ep.resets += 1  # the plant announced a new simulation
        reset = True
        ep.last_us = -1
    ep.session = session
    if stamp == ep.last_us:
        ep.duplicates += 1
        return ACT_DUPLICATE
    if stamp < ep.last_us:
        if ep.last_us - stamp <= ep.stale_us:
            ep.stale += 1  # a late (reordered) copy of an answered frame
            return ACT_STALE
        ep.resets += 1  # time went far backwards: a new simulation
        reset = True
    elif ep.last_us >= 0 and stamp != ep.last_us + ep.frame_us:
        ep.gaps += 1
    ep.last_us = stamp
    return ACT_RESET if reset else ACT_STEP


@njit(cache=True)
def on_frame(data: bytes, sysid: int, compid: int, key: NDArray[np.uint8],
             streams: NDArray[np.int64], sig: NDArray[np.int64], counts: NDArray[np.int64],
             values: NDArray[np.float64], state: NDArray[np.void], fast: bool, dt_s: float,
             core: NDArray[np.void], ref_table: NDArray[np.float64], ref_initial_h_m: float,
             decoded: NDArray[np.float64], row: NDArray[np.float64],
             law_slots: NDArray[np.int64], reply: NDArray[np.uint8]) -> tuple[int, int]:
    """One sensor datagram (see module doc): (ACT_*, how many drops were counted). With
    ``fast`` a frame to step is stepped here (ACT_STEPPED: ``state[0].len`` reply bytes in
    ``reply``); without, or after a reset, the caller steps (:func:`step_reply`)."""
    verdict, stamp, session, dropped = decode_sensors_into(data, sysid, key, streams, counts,
                                                           values)
    if verdict != _codec.SENSOR_OK:
        return ACT_DROP, dropped
    action = lockstep_rule(state, stamp, session)
    if action == ACT_STEP and fast:
        ep = state[0]
        ep.len = step_reply(values, dt_s, core, ref_table, ref_initial_h_m, decoded, row,
                            law_slots, reply, ep.seq, sysid, compid, key, sig)
        ep.seq = (ep.seq + 1) & 0xFF
        ep.steps += 1
        return ACT_STEPPED, dropped
    return action, dropped


@njit(cache=True)
def step_reply(values: NDArray[np.float64], dt_s: float, core: NDArray[np.void],
               ref_table: NDArray[np.float64], ref_initial_h_m: float,
               decoded: NDArray[np.float64], row: NDArray[np.float64],
               law_slots: NDArray[np.int64], reply: NDArray[np.uint8], seq: int, sysid: int,
               compid: int, key: NDArray[np.uint8], sig: NDArray[np.int64]) -> int:
    """One control step on a frame's wire ``values``; the reply datagram's length in
    ``reply`` (see module doc; signed with ``key`` when it is a key, ``sig`` the signing
    stream's link id and last timestamp). ``decoded`` gets the SI sensor values, ``core`` is
    the controller's record (``autopilot.laws._core.CORE``: its ``out`` the step's command
    and debug record), ``row`` the debug record (``law_slots[i]``: the row column of the
    law's i-th extra value)."""
    stamp = int(values[0])
    t, h, hdot, v, gamma, theta, q, x, h_cal = decoded_values(
        stamp, values[1], values[2], values[3], values[4], values[5], values[6], values[7],
        values[8], values[9])
    decoded[0], decoded[1], decoded[2], decoded[3], decoded[4] = t, h, hdot, v, gamma
    decoded[5], decoded[6], decoded[7], decoded[8] = theta, q, x, h_cal
    h_d, hdot_d, hddot_d = reference_at(ref_table, ref_initial_h_m, t)
    inp = core[0].inp
    inp.t_s, inp.h_m, inp.hdot_m_s, inp.v_m_s, inp.gamma_rad = t, h, hdot, v, gamma
    inp.theta_rad, inp.q_rad_s, inp.h_cal_m = theta, q, h_cal
    inp.h_d_m, inp.hdot_d_m_s, inp.hddot_d_m_s2, inp.dt_s = h_d, hdot_d, hddot_d, dt_s
    inp.x_m = x
    ctrl.control_step(core)
    out = core[0].out
    throttle, elevator = actuator_values(out.thrust_n, out.elevator_rad)
    n = _codec.actuator_datagram(reply, stamp & 0xFFFFFFFF, stamp >> 32, _LOCKSTEP, throttle,
                                 elevator, _MODE_HIL, seq, sysid, compid, key, sig)
    debug_row(stamp, h, hdot, out, law_slots, row)
    return n


@njit(cache=True)
def debug_row(stamp: int, h_m: float, hdot_m_s: float, out: Rec, law_slots: NDArray[np.int64],
              row: NDArray[np.float64]) -> None:
    """The debug record of one step (``vehicle.DEBUG_COLUMNS``) from the control core's
    ``out`` record; a law field the flying law does not have is NaN."""
    r = row[:N_ROW_HEAD].view(DEBUG_HEAD)[0]
    r.time_usec, r.h_meas_m, r.hdot_meas_m_s = stamp, h_m, hdot_m_s
    r.h_d_m, r.hdot_d_m_s, r.theta_d_rad = out.h_d_m, out.hdot_d_m_s, out.theta_d_rad
    r.e_h_m, r.e_2u_m_s, r.e_th_rad, r.e_2d_rad_s = (out.e_h_m, out.e_2u_m_s, out.e_th_rad,
                                                     out.e_2d_rad_s)
    r.d_hat_m_s2, r.ndo_gain, r.lyap_ctrl = out.d_hat_m_s2, out.ndo_gain, out.lyap_ctrl
    r.thrust_cmd_n, r.elevator_cmd_rad = out.thrust_n, out.elevator_rad
    r.thrust_unsat_n, r.elevator_unsat_rad = out.thrust_unsat_n, out.elevator_unsat_rad
    r.radar_valid = 1.0 if out.radar_valid else 0.0
    r.height_mode = np.float64(out.height_mode)
    r.eta_est_m, r.eta_mean_m, r.hs_est_m = out.eta_est_m, out.eta_mean_m, out.hs_est_m
    r.failsafe = np.float64(out.failsafe)
    r.radar_healthy = 1.0 if out.radar_healthy else 0.0
    row[N_ROW_HEAD:] = math.nan
    for i in range(out.n_extra):
        row[N_ROW_HEAD + law_slots[i]] = out.extra[i]
