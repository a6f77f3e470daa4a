"""The failsafes compiled with the controller's step (issue 24 item 2; docs/failsafes.md).

Each is armed by its parameter (every one off by default: every flight as before):

- **the radar's health** (:func:`radar_check`, FS_RADAR_ENABLE): each sample is judged on
  its own statistics and against the INS and the sea estimator. A sample is *unhealthy* if
  it is no return (h or hdot not finite); frozen (bit for bit the previous sample: a real
  radar over a moving sea never repeats itself); or inconsistent with its own rate: the
  height predicted by integrating the radar's rate channel (trapezoidal, corrected towards
  the height by ``dt / FS_RADAR_TAU`` while healthy, pure integration while not) more than
  FS_RADAR_JUMP from the measured height (the gate widened by ``0.5 GAP_ACC t_gap^2`` after
  ``t_gap`` s without a return; the prediction restarts after FS_RADAR_TIMEOUT of
  inconsistent samples). A bias step, a spike, a drift (seen as ``drift x TAU`` once
  steady) all break it; a radar whose height and rate agree cannot be told wrong by it.
  Then, once the estimator's mean window is full, the wave the sample implies, h_cal - h,
  must lie within FS_RADAR_GATE + Hs_est of the estimated mean surface: a self-consistent
  sample outside it makes the *INS* the suspect (the radar is still used), unless the radar
  failsafe already flies (a failed radar, consistent again after its prediction restarted,
  is not evidence against the INS).
- **the radar failsafe** (:func:`failsafe_step`): unhealthy for FS_RADAR_TIMEOUT on end,
  with a trusted INS height: latched (until a reset or FS_RADAR_ENABLE 0). The height loop
  then tracks h_cal - eta_mean (the mean surface as last estimated, held still: its rate 0
  and the estimator no longer fed; MSL, 0, if never) and :func:`failsafe_reference` climbs
  from the height at the entry at FS_CLIMB_RATE to FS_CLIMB_HGT (holds the entry's height
  if above it), or follows the reference where that is higher.
- **the INS failsafe** (:data:`FS_INS`): with the radar armed, an INS height inconsistent
  with its own vertical speed V sin(gamma) (the same rate test, :func:`rate_consistent`: a
  jump, a drift), or outside the gate of a self-consistent radar, for FS_RADAR_TIMEOUT on
  end is latched as suspect: the height loop flies on the radar alone (follow mode,
  whatever HGT_MODE) and the radar failsafe cannot fly on it.
- **the hold limit** (FS_HOLD_MAX, with FS_RADAR_ENABLE): the radar hold extrapolates the
  last sample at its rate for at most FS_HOLD_MAX s, then holds the height it reached
  (rate 0): :data:`FS_HOLD` while it does.
- **envelope protection** (:func:`envelope_step`, FS_ENVL_ENABLE): a measured airspeed
  below FS_ASPD_MIN or an angle of attack theta - gamma above FS_AOA_MAX for FS_ENVL_TIME
  on end (and for ``ENVELOPE_HOLD_S`` after the last such step): the thrust command becomes
  THR_MAX and the elevator no more nose-up than Eq. 13's to the pitch gamma + FS_AOA_MAX -
  2 deg.

The configuration is the gains group ``c.fs`` (the FS_* rows, autopilot/laws/base.py), the
state ``s.fs`` (:data:`FAILSAFE_STATE`, restored by a reset). No I/O (style rule 1).
"""

from __future__ import annotations

import math

from numba import njit

from autopilot.laws.layout import StateDecl
from seaskim._jit import cache_depends_on
from seaskim.layout import Record

cache_depends_on(__file__)

_NAN = math.nan

PREDICTOR_STATE: StateDecl = (("pred_m", _NAN), ("rate_m_s", _NAN), ("t_s", _NAN),
                              ("bad_s", 0.0))
"""A height predicted from its own rate channel (:func:`rate_consistent`): the prediction,
the last rate, the last sample's time, how long its samples have been inconsistent."""

FAILSAFE_STATE: StateDecl = (
    ("active", False), ("unhealthy_s", 0.0), ("t0_s", _NAN), ("h0_m", _NAN),
    ("last_h_m", _NAN), ("last_hdot_m_s", _NAN), ("radar", PREDICTOR_STATE),
    ("ins", PREDICTOR_STATE), ("ins_bad_s", 0.0), ("ins_suspect", False),
    ("env_s", 0.0), ("env_until_s", -math.inf), ("rejected", 0), ("first_rejected_s", _NAN))
"""The failsafes' state (``s.fs``): the radar failsafe latched, how long the radar has been
unhealthy (s), the entry's time and INS height above the mean surface, the last sample (the
frozen test), the radar's and the INS's height predicted from their rates, how long the INS
has been suspect and whether it is latched so, how long the envelope has been left and until
when the protection acts, how many radar returns were judged unhealthy and when the first
was."""

FS_RADAR = 1
"""``Debug.failsafe``'s bit of the radar failsafe (flying on the INS, climbing)."""
FS_ENVELOPE = 2
"""The envelope protection acting (low airspeed or high angle of attack)."""
FS_GCS = 4
"""The GCS link lost (set by the vehicle, autopilot/failsafes.py, not by the step)."""
FS_HOLD = 8
"""The radar hold at its limit (FS_HOLD_MAX): the height held, not extrapolated."""
FS_INS = 16
"""The INS suspect: flying on the radar alone."""

GAP_ACC_M_S2 = 10.0
"""The radar rate test's gate grows by 0.5 GAP_ACC t^2 over a gap of t s without a return (the
error of extrapolating a rate through a wave of ~1 g of vertical acceleration)."""
ENVELOPE_HOLD_S = 1.0
"""The envelope protection acts for at least this long after its last out-of-limit step."""
_PROTECT_MARGIN_RAD = math.radians(2.0)


@njit(cache=True)
def rate_consistent(p: Record, jump_m: float, tau_s: float, timeout_s: float, t_s: float,
                    dt_s: float, h_m: float, rate_m_s: float) -> bool:
    """Whether a height sample agrees with its own rate channel integrated (module doc):
    ``p`` (:data:`PREDICTOR_STATE`) coasts on the last rate, is corrected by the trapezoid's
    half step and, while consistent, by ``dt / tau`` of the residual; after a gap the gate
    widens by 0.5 GAP_ACC t_gap^2, and a sample accepted through the widened gate, or after
    ``timeout_s`` of inconsistent samples, restarts the prediction (so a sensor that came
    back, or whose fault is already being flown, is judged afresh). NaN: no sample (it only
    coasts)."""
    last_rate = p.rate_m_s
    if math.isfinite(p.pred_m) and math.isfinite(last_rate):
        p.pred_m += last_rate * dt_s
    if not (math.isfinite(h_m) and math.isfinite(rate_m_s)):
        return True
    gap_s = t_s - p.t_s - dt_s if math.isfinite(p.t_s) else 0.0
    p.t_s = t_s
    p.rate_m_s = rate_m_s
    if not math.isfinite(p.pred_m) or p.bad_s >= timeout_s - 1e-9:
        p.pred_m, p.bad_s = h_m, 0.0  # the first sample, or a restart
        return True
    if math.isfinite(last_rate):  # trapezoidal: the coast above used the last rate
        p.pred_m += 0.5 * (rate_m_s - last_rate) * dt_s
    resid = h_m - p.pred_m
    if abs(resid) <= jump_m:
        p.pred_m += (dt_s / tau_s if dt_s < tau_s else 1.0) * resid
        p.bad_s = 0.0
        return True
    if gap_s > 1e-9 and abs(resid) <= jump_m + 0.5 * GAP_ACC_M_S2 * gap_s * gap_s:
        p.pred_m, p.bad_s = h_m, 0.0  # back after a gap, within what the gap allows
        return True
    p.bad_s += dt_s
    return False


@njit(cache=True)
def radar_check(fs: Record, sea: Record, gate_m: float, jump_m: float, tau_s: float,
                timeout_s: float, mean_tau_s: float, t_s: float, dt_s: float, h_m: float,
                hdot_m_s: float, h_cal_m: float, vz_m_s: float) -> tuple[bool, bool]:
    """(the radar sample is healthy, the INS is): the module doc's tests; keeps what the next
    sample's tests need, and counts the returns judged unhealthy. ``vz_m_s``: the INS's
    vertical speed (V sin(gamma))."""
    ins_ok = rate_consistent(fs.ins, jump_m, tau_s, timeout_s, t_s, dt_s, h_cal_m, vz_m_s)
    consistent = rate_consistent(fs.radar, jump_m, tau_s, timeout_s, t_s, dt_s, h_m, hdot_m_s)
    if not (math.isfinite(h_m) and math.isfinite(hdot_m_s)):
        return False, ins_ok
    frozen = h_m == fs.last_h_m and hdot_m_s == fs.last_hdot_m_s
    fs.last_h_m, fs.last_hdot_m_s = h_m, hdot_m_s
    if frozen or not consistent:
        fs.rejected += 1
        if not math.isfinite(fs.first_rejected_s):
            fs.first_rejected_s = t_s
        return False, ins_ok
    if ins_ok and not fs.active and math.isfinite(h_cal_m) and sea.n * dt_s >= mean_tau_s:
        # the window full, the radar not already failed: a radar consistent with its rate
        hs = sea.hs_m if math.isfinite(sea.hs_m) else 0.0
        if abs((h_cal_m - h_m) - sea.eta_mean_m) > gate_m + hs:
            return True, False
    return True, ins_ok


@njit(cache=True)
def ins_step(fs: Record, timeout_s: float, ins_ok: bool, dt_s: float) -> None:
    """How long the INS has disagreed with a self-consistent radar, and the INS latched as
    suspect after ``timeout_s`` of it (until a reset or FS_RADAR_ENABLE 0)."""
    if ins_ok:
        fs.ins_bad_s = 0.0
        return
    fs.ins_bad_s += dt_s
    if fs.ins_bad_s >= timeout_s - 1e-9:
        fs.ins_suspect = True


@njit(cache=True)
def failsafe_step(fs: Record, timeout_s: float, healthy: bool, t_s: float, dt_s: float,
                  h_ins_m: float) -> None:
    """The unhealthy time and the latch (module doc); ``h_ins_m``: the INS height above the
    mean surface (NaN: no INS or a suspect one, the failsafe cannot fly and does not
    latch)."""
    if healthy:
        fs.unhealthy_s = 0.0
        return
    fs.unhealthy_s += dt_s
    if not fs.active and fs.unhealthy_s >= timeout_s - 1e-9 and math.isfinite(h_ins_m):
        fs.active = True
        fs.t0_s, fs.h0_m = t_s, h_ins_m


@njit(cache=True)
def failsafe_reference(fs: Record, climb_h_m: float, climb_rate_m_s: float, t_s: float,
                       h_d_m: float, hdot_d_m_s: float, hddot_d_m_s2: float
                       ) -> tuple[float, float, float]:
    """The height to hold in the failsafe (m, m/s, m/s^2): from the entry's height up at the
    climb rate to the climb height (above it, the entry's height held), or the reference
    where it is higher."""
    h, rate = fs.h0_m, 0.0
    if h < climb_h_m:
        h += climb_rate_m_s * (t_s - fs.t0_s)
        rate = climb_rate_m_s
        if h >= climb_h_m:
            h, rate = climb_h_m, 0.0
    if h_d_m >= h:
        return h_d_m, hdot_d_m_s, hddot_d_m_s2
    return h, rate, 0.0


@njit(cache=True)
def envelope_step(fs: Record, aspd_min_m_s: float, aoa_max_rad: float, time_s: float,
                  t_s: float, dt_s: float, v_m_s: float, alpha_rad: float) -> bool:
    """Whether the envelope protection acts at this step (module doc): the airspeed below
    its minimum or the angle of attack above its maximum for ``time_s`` on end, and for
    ENVELOPE_HOLD_S after the last such step."""
    if v_m_s < aspd_min_m_s or alpha_rad > aoa_max_rad:
        fs.env_s += dt_s
        if fs.env_s >= time_s - 1e-9:
            fs.env_until_s = t_s + ENVELOPE_HOLD_S
    else:
        fs.env_s = 0.0
    return t_s < fs.env_until_s


@njit(cache=True)
def envelope_elevator(elevator_rad: float, protect_rad: float, g_th: float) -> float:
    """The law's elevator, or the protection's where that pitches the nose down more (the
    pitch acceleration g_th x elevator smaller), whatever the sign convention."""
    if math.isfinite(protect_rad) and (not math.isfinite(elevator_rad)
                                       or g_th * protect_rad < g_th * elevator_rad):
        return protect_rad
    return elevator_rad


PROTECT_MARGIN_RAD = _PROTECT_MARGIN_RAD
"""The protection's pitch target is gamma + FS_AOA_MAX - this."""
