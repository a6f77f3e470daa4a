"""``tecs``: a total-energy controller in the structure of ArduPilot's AP_TECS (Riseborough)
and PX4's TECS: thrust for the total specific energy (rate), pitch for the energy balance.

Specific energies (m^2/s^2): potential SPE = g h (h: the radar height, the height the mode
holds), kinetic SKE = V^2 / 2; rates SPE' = g hdot, SKE' = V V', with V' from the model at the
measured state and the thrust applied over the last step (no accelerometer). Demands: h_d,
hdot_d from the reference, V0 = the airspeed command (CRUISE_SPD unless the gust floor
SPD_GUST_K raises it: ``_attitude.airspeed_command``),
V'_dem = sat(TECS_SPD_K (V0 - V), +-TECS_VACC).

- Total energy STE = SPE + SKE, to thrust. AP_TECS maps the total-energy-rate demand to
  throttle linearly around a trim throttle; here the model inverts it exactly:
      T = [D + m / V (STE'_dem + STE_err / tau + THR_DAMP (STE'_dem - STE') + I_T)] / cos(alpha)
  (tau = TECS_TCONST; I_T the integral of TECS_THR_I STE_err, clamped, frozen in saturation)
  since V (T cos(alpha) - D) / m is the exact specific total energy rate.
- Energy balance SEB = w_p SPE - w_k SKE, to pitch (w = TECS_SPDWGHT in [0, 2]:
  w_k = min(w, 1), w_p = min(2 - w, 1), AP_TECS's TECS_SPDWEIGHT), as in AP_TECS:
      theta_c = theta_trim + (SEB_err + tau SEB'_dem + PTCH_DAMP (SEB'_dem - SEB') + I_P)
                / (V tau g)
  (I_P the integral of TECS_PTCH_I SEB_err, clamped). Pitch is kept inside the angle-of-attack
  envelope around the measured gamma (an AoA limiter; AP_TECS limits pitch itself), then the
  shared command filter and Eq. 13 (the frame: ``autopilot.laws._attitude``).

Gains and the seeds they were chosen on: docs/paper-notes.md.
"""

from __future__ import annotations

import math

from autopilot.laws import register
from autopilot.laws._attitude import (
    AttitudeLaw,
    airspeed_command,
    attitude_finish,
    attitude_frame,
    envelope_pitch,
    lever_cos,
)
from autopilot.laws._shared import _V_MIN, Rec, clip, fmin
from autopilot.laws.kit import njit
from autopilot.paramdef import Param
from seaskim.airframe import G_M_S2

_P = Param


@njit(cache=True)
def tecs_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    """The energies, their rates and errors, the pitch demand for the balance and the thrust
    for the total (module doc)."""
    st, g, att = s.tecs, c.tecs, s.tecs.att
    fr = attitude_frame(c, att, x)
    gr = G_M_S2
    mass, v0, v = c.mass_kg, airspeed_command(c, att, x, fr.lift_n), x.v_m_s
    v_safe = v if v > _V_MIN else _V_MIN
    vdot = (fr.thrust_prev_n * fr.cos_alpha - fr.drag_n) / mass - gr * math.sin(x.gamma_rad)
    vdot_dem = clip(g.spd_k * (v0 - v), -g.vacc, g.vacc)
    e_h = x.h_d_m - x.h_m
    e_2u = x.hdot_m_s - x.hdot_d_m_s
    spe_err, ske_err = gr * e_h, 0.5 * (v0 * v0 - v * v)
    spedot_dem, skedot_dem = gr * x.hdot_d_m_s, v * vdot_dem
    spedot, skedot = gr * x.hdot_m_s, v * vdot
    w = g.spdwght
    w_k, w_p = fmin(w, 1.0), fmin(2.0 - w, 1.0)
    seb_err = w_p * spe_err - w_k * ske_err
    sebdot_dem = w_p * spedot_dem - w_k * skedot_dem
    sebdot = w_p * spedot - w_k * skedot
    tau, imax = g.tconst, g.imax
    st.i_pitch_m2_s2 = clip(st.i_pitch_m2_s2 + x.dt_s * g.ptch_i * seb_err, -imax, imax)
    theta_t = c.theta_d_rad + (seb_err + tau * sebdot_dem + g.ptch_damp * (sebdot_dem - sebdot)
                               + st.i_pitch_m2_s2) / (v_safe * tau * gr)
    ste_err = spe_err + ske_err
    stedot_dem, stedot = spedot_dem + skedot_dem, spedot + skedot
    out.extra[3] = ste_err
    out.extra[4] = seb_err
    out.extra[5] = st.i_thr_m2_s3
    out.extra[6] = st.i_pitch_m2_s2
    # thrust for the total energy: its integral frozen while saturated the way of the error
    i_thr = st.i_thr_m2_s3
    thrust = (fr.drag_n + mass / v_safe * (stedot_dem + ste_err / tau
                                           + g.thr_damp * (stedot_dem - stedot)
                                           + i_thr)) / lever_cos(fr.cos_alpha)
    pushing = ((thrust >= c.thr_max_n and ste_err > 0.0)
               or (thrust <= c.thr_min_n and ste_err < 0.0))
    if not pushing:
        st.i_thr_m2_s3 = clip(i_thr + x.dt_s * g.thr_i * ste_err, -imax, imax)
    attitude_finish(c, att, x, fr, envelope_pitch(c, x, theta_t), thrust, e_h, e_2u,
                    0.5 * (e_h * e_h + e_2u * e_2u), 0.0, 0.0, 4, out)


@register
class Tecs(AttitudeLaw):
    name = "tecs"
    number = 9
    summary = ("total-energy control (AP_TECS / PX4 structure): thrust for the total "
               "specific energy, pitch for the energy balance")
    params = (
        _P("TECS_TCONST", "s", 0.1, 20.0, 0.8, "TECS time constant tau (AP TECS_TIME_CONST)"),
        _P("TECS_THR_DAMP", "s", 0.0, 10.0, 0.5,
           "TECS damping of the total-energy-rate error (AP TECS_THR_DAMP)"),
        _P("TECS_THR_I", "1/s", 0.0, 10.0, 0.1,
           "TECS integrator gain on the total-energy error (AP TECS_INTEG_GAIN)"),
        _P("TECS_PTCH_DAMP", "s", 0.0, 10.0, 0.3,
           "TECS damping of the energy-balance-rate error (AP TECS_PTCH_DAMP)"),
        _P("TECS_PTCH_I", "1/s", 0.0, 10.0, 0.1,
           "TECS integrator gain on the energy-balance error (AP TECS_INTEG_GAIN)"),
        _P("TECS_SPDWGHT", "", 0.0, 2.0, 1.0,
           "TECS speed weight: 0 pitch holds height only, 2 speed only (AP TECS_SPDWEIGHT)"),
        _P("TECS_SPD_K", "1/s", 0.0, 10.0, 1.0, "TECS airspeed-rate demand gain on V0 - V"),
        _P("TECS_VACC", "m/s^2", 0.1, 20.0, 3.0, "TECS airspeed-rate demand limit"),
        _P("TECS_IMAX", "m^2/s^2", 0.0, 1e4, 500.0, "TECS integrator clamps |I_T|, |I_P|"),
    )
    own_fields = ("ste_err_m2_s2", "seb_err_m2_s2", "i_thr_m2_s3", "i_pitch_m2_s2")
    own_state = (("i_thr_m2_s3", 0.0), ("i_pitch_m2_s2", 0.0))  # I_T, I_P
    step = tecs_step
