"""The height-through-attitude laws' step, compiled (``autopilot/laws/_core.py`` is the
interface; docs/paper-notes.md section 28): the command filter, the airspeed loop, lift
inverted to attitude, and ``ndoab-lift`` / ``bs-lift`` / ``tecs`` / ``pid-lift``'s pitch
demands and thrust."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.laws import _layout, _shared
from autopilot.laws._layout import *  # noqa: F403 (the slot names)
from autopilot.laws._shared import *  # noqa: F403 (the shared parts)
from autopilot.laws._shared import _COS_MIN, _NAN, _V_MIN, _k, _min, _write_debug
from seaskim import _kernels
from seaskim._jit import cache_depends_on
from seaskim._kernels import channels, lift_drag
from seaskim.airframe import G_M_S2

cache_depends_on(__file__, _kernels.__file__, _layout.__file__, _shared.__file__)

# ---- height through attitude, speed through thrust ---------------------------------------
@njit(cache=True)
def lever_cos(cos_alpha: float) -> float:
    """cos(alpha) for the 1 / cos(alpha) of a thrust law, at least 0.1 (|alpha| < 84 deg)."""
    return cos_alpha if cos_alpha > _COS_MIN else _COS_MIN


@njit(cache=True)
def command_filter(st: np.ndarray, b: int, command: float, w: float, zeta: float,
                   theta: float, q: float, dt_s: float) -> tuple[float, float, float]:
    """Second-order command filter theta_f'' = w^2 (theta_c - theta_f) - 2 zeta w theta_f'
    (state at ``st[b + A_FILT_*]``): semi-implicit Euler at the control period, started at
    the measured pitch and rate; (theta_f, theta_f', theta_f'') of this step."""
    if st[b + A_FILT_ON] == 0.0 or not math.isfinite(st[b + A_FILT_V] + st[b + A_FILT_R]):
        st[b + A_FILT_V] = theta
        st[b + A_FILT_R] = q
        st[b + A_FILT_ON] = 1.0
    value, rate = st[b + A_FILT_V], st[b + A_FILT_R]
    accel = w * w * (command - value) - 2.0 * zeta * w * rate
    rate_new = rate + dt_s * accel
    st[b + A_FILT_R] = rate_new
    st[b + A_FILT_V] = value + dt_s * rate_new
    return value, rate, accel


@njit(cache=True)
def speed_hold(g: np.ndarray, st: np.ndarray, b: int, v: float, gamma: float, cos_alpha: float,
               drag: float, dt_s: float) -> float:
    """The airspeed loop (realistic-sea-skimming section 4 item 5), unsaturated thrust (N):

        T = (m (kV (V0 - V) + kI int(V0 - V) + g sin(gamma)) + D) / cos(alpha)

    the integral (``st[b + A_SPD_I]``) clamped to +-SPD_IMAX and frozen while the thrust is
    saturated in the direction of the error (anti-windup)."""
    m = g[G_MASS]
    err = g[G_V0] - v
    cos_a = lever_cos(cos_alpha)
    base = m * (g[G_SPD_KV] * err + G_M_S2 * math.sin(gamma)) + drag
    thrust = (base + m * g[G_SPD_KI] * st[b + A_SPD_I]) / cos_a
    pushing = ((thrust >= g[G_THR_MAX] and err > 0.0)
               or (thrust <= g[G_THR_MIN] and err < 0.0))
    if not pushing:
        imax = g[G_SPD_IMAX]
        st[b + A_SPD_I] = clip(st[b + A_SPD_I] + err * dt_s, -imax, imax)
    return thrust


@njit(cache=True)
def alpha_for_lift(g: np.ndarray, accel_m_s2: float, v: float, gamma: float) -> float:
    """Lift inverted to attitude (section 4 item 2): the angle of attack (rad) whose lift gives
    the vertical acceleration ``accel_m_s2`` = L cos(gamma) / m at the measured V and gamma,
    alpha_c = sat((m u_c / (qbar S cos(gamma)) - CL0) / CLa) within [ATT_AMIN, ATT_AMAX].
    Without lift authority (qbar S cos(gamma) ~ 0) the upper limit if lift is wanted, else the
    lower one."""
    a_min, a_max = g[G_ATT_AMIN], g[G_ATT_AMAX]
    qs_cos = 0.5 * g[G_RHO] * g[G_AREA] * v * v * math.cos(gamma)
    if qs_cos > 1e-6:
        raw = (g[G_MASS] * accel_m_s2 / qs_cos - g[G_CL0]) / g[G_CLA]
    else:
        raw = a_max if accel_m_s2 > 0.0 else a_min
    return clip(raw, a_min, a_max)


@njit(cache=True)
def attitude_law_step(g: np.ndarray, st: np.ndarray, law: int, h: float, hdot: float,
                      v: float, gamma: float, theta: float, q: float, valid: bool, h_d: float,
                      hdot_d: float, hddot_d: float, dt_s: float, out: np.ndarray) -> None:
    """One step of an attitude law (ndoab-lift, bs-lift, tecs, pid-lift).

    The model at the measured state (lift, drag, pitch channel), the law's pitch demand
    theta_c (kept inside the angle-of-attack envelope around gamma), the command filter,
    Eq. 13 tracking theta_f with its rates, the thrust (airspeed loop, or TECS's), saturation
    and the debug record (theta_d = theta_f; extra: theta_c, theta_f, V0 - V, then the law's
    own values).
    """
    k = _k(g)
    _, _, f_th, g_th = channels(v, gamma, theta, q, k)
    alpha = theta - gamma
    if not math.isfinite(alpha):
        alpha = _NAN
    lift, drag = lift_drag(k[0] * v * v, alpha, k)
    b = S_ATT + N_ATT * (law - LAW_NDOAB_LIFT)
    thrust_prev = st[b + A_TPREV] if st[b + A_TPREV_ON] != 0.0 else g[G_THRUST_TRIM]
    cos_alpha = math.cos(alpha)  # NaN for a non-finite alpha
    mass, v0, a_min, a_max = g[G_MASS], g[G_V0], g[G_ATT_AMIN], g[G_ATT_AMAX]
    d_hat = 0.0
    gain = 0.0
    n_own = 0
    own0 = own1 = own2 = own3 = 0.0
    # TECS's rates for its thrust (STE'_dem, STE', STE_err, V)
    stedot_dem = stedot = ste_err = v_safe = 0.0
    if law == LAW_NDOAB_LIFT or law == LAW_BS_LIFT:
        # backstepping on hddot = f0 + u + d with u = L cos(gamma) / m (G = 1 in Eq. 21)
        inv_m = 1.0 / mass
        f0 = (thrust_prev * math.sin(theta) - drag * math.sin(gamma)) * inv_m - G_M_S2
        u_applied = lift * math.cos(gamma) * inv_m
        k1 = g[G_LIFT_K1]
        e_h = h_d - h
        e_2u = hdot - hdot_d - k1 * e_h
        if law == LAW_NDOAB_LIFT:  # d_hat = z + L hdot, d_hat(0) = 0
            if st[S_NDO_ON] != 0.0 and not math.isfinite(st[S_NDO_Z]):
                st[S_NDO_ON] = 0.0  # a non-finite state (absurd inputs) restarts the observer
            gain = ndo_gain(g[G_LIFT_L0], g[G_LIFT_KH], g[G_LIFT_KHD], e_h, hdot)
            d_hat = ndo_estimate(st, gain, hdot)
            # Eq. 15, one Euler step with the lift acceleration applied over this step
            ndo_advance(st, gain, hdot, f0, 1.0, u_applied, dt_s)
        u_c = backstepping_u(f0, 1.0, e_h, e_2u, hddot_d, d_hat, k1, g[G_LIFT_K3])
        alpha_c = alpha_for_lift(g, u_c, v, gamma)
        lyap = 0.5 * (e_h * e_h + e_2u * e_2u)
        n_own = 4
        own0, own1, own2, own3 = u_c, u_applied, f0, alpha_c
        theta_c = alpha_c + gamma
    elif law == LAW_TECS:
        gr = G_M_S2
        v_safe = v if v > _V_MIN else _V_MIN
        vdot = (thrust_prev * cos_alpha - drag) / mass - gr * math.sin(gamma)
        vacc = g[G_TECS_VACC]
        vdot_dem = clip(g[G_TECS_SPD_K] * (v0 - v), -vacc, vacc)
        e_h = h_d - h
        e_2u = hdot - hdot_d
        spe_err, ske_err = gr * e_h, 0.5 * (v0 * v0 - v * v)
        spedot_dem, skedot_dem = gr * hdot_d, v * vdot_dem
        spedot, skedot = gr * hdot, v * vdot
        w = g[G_TECS_SPDWGHT]
        w_k, w_p = _min(w, 1.0), _min(2.0 - w, 1.0)
        seb_err = w_p * spe_err - w_k * ske_err
        sebdot_dem = w_p * spedot_dem - w_k * skedot_dem
        sebdot = w_p * spedot - w_k * skedot
        tau, imax = g[G_TECS_TCONST], g[G_TECS_IMAX]
        i_pitch = clip(st[S_TECS_I_PITCH] + dt_s * g[G_TECS_PTCH_I] * seb_err, -imax, imax)
        st[S_TECS_I_PITCH] = i_pitch
        theta_t = g[G_THETA_D] + (seb_err + tau * sebdot_dem
                                  + g[G_TECS_PTCH_DAMP] * (sebdot_dem - sebdot)
                                  + i_pitch) / (v_safe * tau * gr)
        ste_err = spe_err + ske_err
        stedot_dem, stedot = spedot_dem + skedot_dem, spedot + skedot
        lyap = 0.5 * (e_h * e_h + e_2u * e_2u)
        n_own = 4
        own0, own1, own2, own3 = ste_err, seb_err, st[S_TECS_I_THR], i_pitch
        theta_c = clip(theta_t, gamma + a_min, gamma + a_max)
    elif law == LAW_PID_LIFT:
        e_h = h_d - h
        edot = hdot_d - hdot
        e_2u = -edot
        imax = g[G_PIDL_IMAX]
        integral = clip(st[S_PIDL_I] + e_h * dt_s, -imax, imax)
        st[S_PIDL_I] = integral
        lyap = 0.5 * (e_h * e_h + edot * edot)
        n_own = 1
        own0 = integral
        theta_p = (g[G_THETA_D] + g[G_PIDL_KP] * e_h + g[G_PIDL_KI] * integral
                   + g[G_PIDL_KD] * edot)
        theta_c = clip(theta_p, gamma + a_min, gamma + a_max)
    else:
        e_h = e_2u = lyap = theta_c = _NAN
    theta_f, thd_f, thdd_f = command_filter(st, b, theta_c, g[G_ATT_W], g[G_ATT_Z], theta, q,
                                            dt_s)
    elevator, e_th, e_2d = pitch_law(f_th, g_th, theta_f, theta, q, g[G_ATT_A2], g[G_ATT_A4],
                                     thd_f, thdd_f)
    if law == LAW_TECS:
        cos_a = lever_cos(cos_alpha)
        tconst = g[G_TECS_TCONST]
        i_thr = st[S_TECS_I_THR]
        thrust = (drag + mass / v_safe * (stedot_dem + ste_err / tconst
                                          + g[G_TECS_THR_DAMP] * (stedot_dem - stedot)
                                          + i_thr)) / cos_a
        pushing = ((thrust >= g[G_THR_MAX] and ste_err > 0.0)
                   or (thrust <= g[G_THR_MIN] and ste_err < 0.0))
        if not pushing:
            imax = g[G_TECS_IMAX]
            st[S_TECS_I_THR] = clip(i_thr + dt_s * g[G_TECS_THR_I] * ste_err, -imax, imax)
    else:
        thrust = speed_hold(g, st, b, v, gamma, cos_alpha, drag, dt_s)
    thrust_cmd = sat_thrust(thrust, g[G_THR_MIN], g[G_THR_MAX])
    st[b + A_TPREV] = thrust_cmd
    st[b + A_TPREV_ON] = 1.0
    out[O_THRUST] = thrust_cmd
    out[O_ELEVATOR] = sat_elevator(elevator, g[G_ELEV_MAX])
    _write_debug(out, h_d, hdot_d, theta_f, e_h, e_2u, e_th, e_2d, d_hat, gain, lyap, thrust,
                 elevator, False, valid)
    out[O_N_EXTRA] = 3.0 + n_own
    out[O_EXTRA] = theta_c
    out[O_EXTRA + 1] = theta_f
    out[O_EXTRA + 2] = v0 - v
    out[O_EXTRA + 3] = own0
    out[O_EXTRA + 4] = own1
    out[O_EXTRA + 5] = own2
    out[O_EXTRA + 6] = own3
