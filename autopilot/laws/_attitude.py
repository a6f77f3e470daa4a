"""The parts the height-through-attitude laws share (``ndoab-lift``, ``bs-lift``, ``tecs``,
``pid-lift``; realistic-sea-skimming section 4; docs/paper-notes.md section 28): their
parameter rows, their family class and their compiled frame.

These laws make height with the wing (pitch, hence angle of attack, hence lift) and hold
airspeed with thrust. Each law's step reads the frame (:func:`attitude_frame`: the model at
the measured state), computes its pitch demand ``theta_c`` and its thrust (the airspeed loop
:func:`speed_hold`, or its own) and ends with :func:`attitude_finish`: the pitch limit
(``theta_c`` no higher than ATT_PMAX; 90 deg, off, by default), the second-order command
filter (:func:`command_filter`: theta_f and its two derivatives), the pitch law of
Eq. 13 tracking theta_f, saturation and the debug record (theta_d = theta_f; extra:
theta_c, theta_f, V_cmd - V, then the law's own values from ``out.extra[3]`` on).

Each law keeps the frame's state (:data:`FRAME_STATE`) as ``s.<key>.att``.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import ClassVar

from numba import njit

from autopilot.laws import _shared
from autopilot.laws._shared import (
    _COS_MIN,
    _NAN,
    Rec,
    airframe,
    clip,
    pitch_law,
    sat_thrust,
    write_out,
)
from autopilot.laws.base import Law
from autopilot.laws.layout import StateDecl
from autopilot.paramdef import Param
from seaskim import _kernels
from seaskim._jit import cache_depends_on
from seaskim._kernels import channels, lift_drag
from seaskim.airframe import G_M_S2
from seaskim.envelope import EnvelopeLimits

cache_depends_on(__file__, _kernels.__file__, _shared.__file__)

_ENV = EnvelopeLimits()
_P = Param

ATTITUDE_PARAMS: tuple[Param, ...] = (
    _P("ATT_FILT_W", "rad/s", 1.0, 100.0, 15.0,
       "Pitch command filter natural frequency (2nd order; lift laws, TECS, PID-lift)"),
    _P("ATT_FILT_Z", "", 0.3, 2.0, 1.0, "Pitch command filter damping ratio"),
    _P("ATT_A2", "1/s", 0.01, 100, 8.0,
       "Pitch-loop alpha2 of Eq. 13 for the attitude laws (tracks theta_f)"),
    _P("ATT_A4", "1/s", 0.01, 100, 20.0, "Pitch-loop alpha4 of Eq. 13 for the attitude laws"),
    _P("ATT_AMIN", "deg", -10.0, 0.0, round(math.degrees(_ENV.alpha_min_rad), 9),
       "Lowest commanded angle of attack (envelope, seaskim.envelope)"),
    _P("ATT_AMAX", "deg", 1.0, 15.0, round(math.degrees(_ENV.alpha_max_rad), 9),
       "Highest commanded angle of attack (envelope, seaskim.envelope)"),
    _P("ATT_PMAX", "deg", 5.0, 90.0, 90.0,
       "Highest pitch attitude commanded (90: off; ArduPlane's PTCH_LIM_MAX_DEG, 20 by "
       "default)"),
    _P("SPD_KV", "1/s", 0.0, 20.0, 1.0, "Airspeed loop proportional gain kV (thrust)"),
    _P("SPD_KI", "1/s^2", 0.0, 20.0, 0.2, "Airspeed loop integral gain kI (thrust)"),
    _P("SPD_IMAX", "m", 0.0, 1000.0, 50.0, "Airspeed loop integrator clamp |int(V0 - V) dt|"),
    _P("SPD_GUST_K", "", 0.0, 20.0, 0.0,
       "Gust floor on the airspeed command: V_cmd = max(CRUISE_SPD, SPD_GUST_VS + this x the "
       "measured airspeed's gust RMS), at most SPD_GUST_VMAX (0: off, V_cmd = CRUISE_SPD)"),
    _P("SPD_GUST_VS", "m/s", 0.0, 40.0, 16.0, "Gust floor's intercept (m/s at zero gust RMS)"),
    _P("SPD_GUST_TAU", "s", 1.0, 600.0, 30.0,
       "Gust floor: time constant of the airspeed error's mean square"),
    _P("SPD_GUST_VMAX", "m/s", 10.0, 40.0, 31.0,
       "Gust floor: the highest airspeed command it gives"),
    _P("SPD_GUST_S0", "m/s", 0.0, 20.0, 0.0,
       "Gust floor: the gust RMS assumed at the first step, before any is measured"),
    _P("SPD_LIFT_ON", "", 0, 1, 0,
       "Lift-margin floor on the airspeed command: 1 multiplies V_cmd by sqrt(r / (1 + "
       "SPD_LIFT_DB)) while the measured lift ratio r (the model's lift at the measured alpha "
       "and V over m g, mean over SPD_LIFT_TAU) is above 1 + SPD_LIFT_DB (0: off)",
       integer=True),
    _P("SPD_LIFT_DB", "", 0.0, 1.0, 0.1,
       "Lift-margin floor: the lift ratio's dead band (0.1: 1.3 sigma of the realistic "
       "preset's airframe draws)"),
    _P("SPD_LIFT_TAU", "s", 1.0, 600.0, 60.0,
       "Lift-margin floor: time constant of the lift ratio's running mean"),
    _P("SPD_LIFT_VMAX", "m/s", 10.0, 40.0, 35.0,
       "Lift-margin floor: the highest airspeed command it gives"),
)
"""Rows read by every attitude law (declared once, on ``ndoab-lift``; the others read them):
``c.att`` and ``c.spd``."""

FRAME_STATE: StateDecl = (
    ("filt_rad", 0.0), ("filt_rate_rad_s", 0.0), ("filt_on", False),  # theta_f, theta_f'
    ("spd_i_m", 0.0),  # the airspeed loop's int (V_cmd - V) dt
    ("gust_mean_m_s", 0.0), ("gust_ms_m2_s2", 0.0),  # the gust floor's m and s^2 of V_cmd - V
    ("v_cmd_m_s", _NAN),  # the airspeed command of the last step (NaN before the first)
    ("lift_ratio", 1.0),  # the lift-margin floor's running mean of L_model / (m g)
    ("thrust_prev_n", 0.0), ("thrust_prev_on", False),  # thrust applied over the last step
)
"""One attitude law's frame state (``s.<key>.att``)."""
_E_MAX_M_S = 50.0  # the gust floor's error is clipped to +-this (a 1e30 V cannot overflow s)


class AttitudeLaw(Law):
    """Height through attitude, speed through thrust: the frame of the attitude laws (module
    doc). ``Debug.extra`` holds :attr:`base_fields` then the subclass's :attr:`own_fields`
    (``debug_fields`` is their concatenation); ``state`` is the frame's state as ``att``
    then :attr:`own_state`."""

    base_fields: ClassVar[tuple[str, ...]] = ("theta_c_rad", "theta_f_rad", "v_err_m_s")
    own_fields: ClassVar[tuple[str, ...]] = ()
    own_state: ClassVar[StateDecl] = ()
    reads = ATTITUDE_PARAMS

    def __init_subclass__(cls, **kw: object) -> None:
        super().__init_subclass__(**kw)
        cls.debug_fields = cls.base_fields + cls.own_fields
        cls.state = (("att", FRAME_STATE), *cls.own_state)


AttitudeFrame = namedtuple("AttitudeFrame", ("f_th", "g_th", "lift_n", "drag_n", "cos_alpha",
                                             "thrust_prev_n"))
"""The model at the measured state: the pitch channel (f_th, g_the), lift and drag (N),
cos(alpha) (NaN for a non-finite alpha) and the thrust applied over the last step (the trim
thrust before the first)."""


@njit(cache=True)
def attitude_frame(c: Rec, att: Rec, x: Rec) -> AttitudeFrame:
    """The model at the measured state (module doc); ``att`` the law's frame state."""
    k = airframe(c)
    _, _, f_th, g_th = channels(x.v_m_s, x.gamma_rad, x.theta_rad, x.q_rad_s, k)
    alpha = x.theta_rad - x.gamma_rad
    if not math.isfinite(alpha):
        alpha = _NAN
    lift, drag = lift_drag(k[0] * x.v_m_s * x.v_m_s, alpha, k)
    thrust_prev = att.thrust_prev_n if att.thrust_prev_on else c.thrust_trim_n
    return AttitudeFrame(f_th, g_th, lift, drag, math.cos(alpha), thrust_prev)


@njit(cache=True)
def lever_cos(cos_alpha: float) -> float:
    """cos(alpha) for the 1 / cos(alpha) of a thrust law, at least 0.1 (|alpha| < 84 deg)."""
    return cos_alpha if cos_alpha > _COS_MIN else _COS_MIN


@njit(cache=True)
def command_filter(att: Rec, command: float, w: float, zeta: float, theta: float, q: float,
                   dt_s: float) -> tuple[float, float, float]:
    """Second-order command filter theta_f'' = w^2 (theta_c - theta_f) - 2 zeta w theta_f'
    (state in ``att``): semi-implicit Euler at the control period, started at the measured
    pitch and rate; (theta_f, theta_f', theta_f'') of this step."""
    if not att.filt_on or not math.isfinite(att.filt_rad + att.filt_rate_rad_s):
        att.filt_rad = theta
        att.filt_rate_rad_s = q
        att.filt_on = True
    value, rate = att.filt_rad, att.filt_rate_rad_s
    accel = w * w * (command - value) - 2.0 * zeta * w * rate
    rate_new = rate + dt_s * accel
    att.filt_rate_rad_s = rate_new
    att.filt_rad = value + dt_s * rate_new
    return value, rate, accel


@njit(cache=True)
def airspeed_command(c: Rec, att: Rec, x: Rec, lift_n: float) -> float:
    """The airspeed command V_cmd (m/s) of this step: CRUISE_SPD, raised in gusts by the gust
    floor (docs/paper-notes.md 40; PX4's FW_WIND_ARSP_SC raises the minimum airspeed with the
    wind the same way):

        m' = (e - m) / SPD_GUST_TAU,   s^2' = ((e - m)^2 - s^2) / SPD_GUST_TAU,
        e = V_cmd(last step) - V,
        V_cmd = min(max(CRUISE_SPD, SPD_GUST_VS + SPD_GUST_K s), max(CRUISE_SPD, SPD_GUST_VMAX))

    then, with SPD_LIFT_ON, the lift-margin floor: V_cmd sqrt(r / (1 + SPD_LIFT_DB)), at most
    SPD_LIFT_VMAX, while the lift ratio r (:func:`lift_ratio`, of the frame's model lift
    ``lift_n``) is above 1 + SPD_LIFT_DB.

    s is the RMS of the airspeed error about its running mean m: the gusts, not a slow error
    such as a descent's; on a plant without turbulence it stays near 0 and V_cmd is
    CRUISE_SPD. s^2 starts at SPD_GUST_S0^2 (0 by default): a flight can start fast and slow
    down as it learns the gusts are small. SPD_GUST_K 0 (the default) is CRUISE_SPD exactly;
    s is measured all the same (:func:`gust_rms`; the lift laws' NDO fade reads it). A
    non-finite V leaves s as it was."""
    v0 = c.v0_m_s
    g = c.spd
    if math.isfinite(att.v_cmd_m_s):
        prev = att.v_cmd_m_s
    else:  # the first step: the gusts are assumed SPD_GUST_S0 until measured
        prev = v0
        att.gust_ms_m2_s2 = g.gust_s0 * g.gust_s0
    e = clip(prev - x.v_m_s, -_E_MAX_M_S, _E_MAX_M_S)
    if math.isfinite(e):
        a = x.dt_s / g.gust_tau
        a = a if a < 1.0 else 1.0
        att.gust_mean_m_s += a * (e - att.gust_mean_m_s)
        d = e - att.gust_mean_m_s
        att.gust_ms_m2_s2 += a * (d * d - att.gust_ms_m2_s2)
    if g.gust_k > 0.0:
        v_cmd = clip(g.gust_vs + g.gust_k * gust_rms(att), v0, max(v0, g.gust_vmax))
    else:
        v_cmd = v0
    r = lift_ratio(c, att, x, lift_n)
    if g.lift_on > 0.5 and r > 1.0 + g.lift_db:
        v_cmd = clip(v_cmd * math.sqrt(r / (1.0 + g.lift_db)), v_cmd, max(v_cmd, g.lift_vmax))
    att.v_cmd_m_s = v_cmd
    return v_cmd


_RATIO_MAX = 4.0  # a step's lift ratio beyond +-this is a bad reading (4 g), left out of r


@njit(cache=True)
def lift_ratio(c: Rec, att: Rec, x: Rec, lift_n: float) -> float:
    """The lift-margin floor's lift ratio r, updated by this step (docs/paper-notes.md 45):

        r' = (qbar S (CL0 + CLa alpha) / (m g) - r) / SPD_LIFT_TAU,   r(0) = 1,

    with the controller's model (CL0, CLa, m) at the measured V and alpha = theta - gamma:
    ``lift_n``, the frame's (:func:`attitude_frame`).
    Averaged over a minute the lift is the weight, so r is how much more lift the model says
    the wing makes than the aircraft needs: 1 on the model's airframe, 1 / 0.73 on one with
    27 % less lift. Flying at V sqrt(r) restores the model's angle of attack, as the stall
    speed grows with the square root of the load factor (PX4's FW_AIRSPD_MIN scaling with
    bank, PX4 PR 7575). Measured whether or not SPD_LIFT_ON. A step whose ratio is not finite
    or beyond +-4 (a bad reading: 1e30 m/s) leaves r as it was."""
    sample = lift_n / (c.mass_kg * G_M_S2)
    if math.isfinite(sample) and abs(sample) <= _RATIO_MAX:
        a = x.dt_s / c.spd.lift_tau
        a = a if a < 1.0 else 1.0
        att.lift_ratio += a * (sample - att.lift_ratio)
    return att.lift_ratio


@njit(cache=True)
def gust_rms(att: Rec) -> float:
    """The airspeed gusts' RMS s (m/s) the airspeed loop has measured so far
    (:func:`airspeed_command`; 0 before its first step)."""
    ms = att.gust_ms_m2_s2
    return math.sqrt(ms) if ms > 0.0 else 0.0


@njit(cache=True)
def speed_hold(c: Rec, att: Rec, x: Rec, fr: AttitudeFrame) -> float:
    """The airspeed loop (realistic-sea-skimming section 4 item 5), unsaturated thrust (N):

        T = (m (kV (V_cmd - V) + kI int(V_cmd - V) + g sin(gamma)) + D) / cos(alpha)

    V_cmd from :func:`airspeed_command`; the integral (``att.spd_i_m``) clamped to +-SPD_IMAX
    and frozen while the thrust is saturated in the direction of the error (anti-windup)."""
    m = c.mass_kg
    err = airspeed_command(c, att, x, fr.lift_n) - x.v_m_s
    cos_a = lever_cos(fr.cos_alpha)
    base = m * (c.spd.kv * err + G_M_S2 * math.sin(x.gamma_rad)) + fr.drag_n
    thrust = (base + m * c.spd.ki * att.spd_i_m) / cos_a
    pushing = ((thrust >= c.thr_max_n and err > 0.0)
               or (thrust <= c.thr_min_n and err < 0.0))
    if not pushing:
        imax = c.spd.imax
        att.spd_i_m = clip(att.spd_i_m + err * x.dt_s, -imax, imax)
    return thrust


@njit(cache=True)
def alpha_for_lift(c: Rec, accel_m_s2: float, v: float, gamma: float) -> float:
    """Lift inverted to attitude (section 4 item 2): the angle of attack (rad) whose lift gives
    the vertical acceleration ``accel_m_s2`` = L cos(gamma) / m at the measured V and gamma,
    alpha_c = sat((m u_c / (qbar S cos(gamma)) - CL0) / CLa) within [ATT_AMIN, ATT_AMAX].
    Without lift authority (qbar S cos(gamma) ~ 0) the upper limit if lift is wanted, else the
    lower one."""
    a_min, a_max = c.att.amin_rad, c.att.amax_rad
    qs_cos = 0.5 * c.rho_kg_m3 * c.area_m2 * v * v * math.cos(gamma)
    if qs_cos > 1e-6:
        raw = (c.mass_kg * accel_m_s2 / qs_cos - c.cl0) / c.cl_alpha
    else:
        raw = a_max if accel_m_s2 > 0.0 else a_min
    return clip(raw, a_min, a_max)


@njit(cache=True)
def envelope_pitch(c: Rec, x: Rec, theta_rad: float) -> float:
    """A pitch demand kept inside the angle-of-attack envelope around the measured gamma."""
    return clip(theta_rad, x.gamma_rad + c.att.amin_rad, x.gamma_rad + c.att.amax_rad)


@njit(cache=True)
def attitude_finish(c: Rec, att: Rec, x: Rec, fr: AttitudeFrame, theta_c: float,
                    thrust_n: float, e_h: float, e_2u: float, lyap: float, d_hat: float,
                    gain: float, n_own: int, out: Rec) -> None:
    """The command filter, Eq. 13 tracking theta_f with its rates, saturation and the debug
    record (module doc); the law's ``n_own`` values are in ``out.extra[3:]`` already."""
    if theta_c > c.att.pmax_rad:
        theta_c = c.att.pmax_rad
    theta_f, thd_f, thdd_f = command_filter(att, theta_c, c.att.filt_w, c.att.filt_z,
                                            x.theta_rad, x.q_rad_s, x.dt_s)
    elevator, e_th, e_2d = pitch_law(fr.f_th, fr.g_th, theta_f, x.theta_rad, x.q_rad_s,
                                     c.att.a2, c.att.a4, thd_f, thdd_f)
    applied = sat_thrust(thrust_n, c.thr_min_n, c.thr_max_n)
    att.thrust_prev_n = applied
    att.thrust_prev_on = True
    write_out(c, x, out, thrust_n, applied, elevator, theta_f, e_h, e_2u, e_th, e_2d, d_hat,
              gain, lyap)
    out.singular = False
    out.n_extra = 3 + n_own
    out.extra[0] = theta_c
    out.extra[1] = theta_f
    out.extra[2] = (att.v_cmd_m_s if math.isfinite(att.v_cmd_m_s) else c.v0_m_s) - x.v_m_s
