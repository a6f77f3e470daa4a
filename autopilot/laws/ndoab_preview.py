"""Height through lift with a preview of the sea (issue 23): ``ndoab-preview``.

``ndoab-lift``'s law (the radar-height channel y'' = f0 + u + d, u = L cos(gamma) / m,
backstepping and the NDO of Eq. 15/20) with the reference built from the surface that the
forward-looking sensor's prediction expects (``autopilot.preview``: the model in ``s.pv``):

- the predicted surface at the aircraft now, eta_p (and its rate and acceleration along the
  track at the ground speed), is the known part of the wave: f = f0 - eta_p'' (d is then
  only the residual: turbulence, the model's error, the prediction's error, which the NDO
  estimates);
- the path flown is h_cmd above the shaped surface eta_s: each predicted component through
  the zero-phase 1 / (1 + (r / PV_WC)^4) of its encounter frequency r (a preview is
  non-causal: no phase is lost); in radar height the reference is h_ref = h_cmd + eta_s -
  eta_p, with its rate;
- its acceleration is the feed-forward, taken PV_LEAD ahead (the servo's lag) and held within
  +-PV_ACC_MAX (the airframe's load factor: 1 +- PV_ACC_MAX / g);
- the second-order pitch command filter (ATT_FILT_W, ATT_FILT_Z) would delay that
  feed-forward by 2 zeta / w (0.4 s on the honest plant's gains); the predicted jerk and snap
  undo it: theta_c += PV_INV (2 zeta / w theta_ff' + theta_ff'' / w^2) with theta_ff =
  alpha_ff + gamma_ff, alpha_ff' from the lift slope (dalpha = m du / (qbar S cos(gamma)
  CLa), du the predicted jerk) and gamma_ff' the predicted acceleration over V, the whole
  within the angle-of-attack envelope.

In height mode clearance (with PV_CLR 1, the failsafe not flying) the path is the higher of
h_cmd above the model's mean level and a floor above the surface shaped by PV_CLR_WC:
z_ref = max(mean + h_cmd, eta_s + H_MIN + PV_CLR_K Hs_r), Hs_r the significant height of the
predicted waves that shaping leaves out (``autopilot.preview.residual_hs_rec``). It is
ndoab-lift's clearance mode (max(h_cmd, H_MIN + HGT_CLR_K Hs_est) above the mean surface)
with the mean surface replaced by the part of the sea the aircraft can follow, and Hs by
what it cannot: as PV_CLR_WC -> 0 the two are the same. On the floor the surface's rate,
acceleration and lead are the feed-forward, as in follow mode; above the mean, none. The
debug record's h_d is the path above the shaped surface (z_ref - eta_s).

With no fit yet, outside the predictable zone, in height mode mean (or clearance with PV_CLR
0), or with no along-track position, it flies ``ndoab-lift``'s step (the same state). The NDO
and the gains are ``ndoab-lift``'s (LIFT_*, ATT_*, SPD_*).
"""

from __future__ import annotations

import math

from autopilot import preview
from autopilot.laws import ndoab_lift, register
from autopilot.laws._attitude import (
    ATTITUDE_PARAMS,
    AttitudeLaw,
    alpha_for_lift,
    attitude_finish,
    attitude_frame,
    envelope_pitch,
    speed_hold,
)
from autopilot.laws._shared import (
    NDO_STATE,
    Rec,
    backstepping_u,
    clip,
    ndo_advance,
    ndo_estimate,
    ndo_gain,
)
from autopilot.laws.kit import njit
from autopilot.laws.ndoab_lift import LIFT_PARAMS, gust_fade, lift_step
from autopilot.paramdef import Param
from autopilot.preview import (
    inside_zone,
    mean_level_rec,
    residual_hs_rec,
    surface_jets_both_rec,
    surface_jets_rec,
)
from seaskim._jit import cache_depends_on
from seaskim.airframe import G_M_S2

cache_depends_on(__file__, ndoab_lift.__file__, preview.__file__)  # beyond the kit's (njit)
_P = Param
PREVIEW_PARAMS: tuple[Param, ...] = (
    _P("PV_WC", "rad/s", 0.5, 50.0, 4.0,
       "Preview: zero-phase shaping of the predicted surface, 1/(1+(r/wc)^4) of each "
       "component's encounter frequency"),
    _P("PV_LEAD", "s", 0.0, 1.0, 0.05, "Preview: the feed-forward's lead (servo lag)"),
    _P("PV_ACC_MAX", "m/s^2", 0.0, 50.0, 9.8,
       "Preview: feed-forward acceleration limit (load factor 1 +- this / g)"),
    _P("PV_INV", "", 0.0, 1.0, 1.0,
       "Preview: fraction of the pitch command filter's lag undone by the predicted jerk"),
    _P("PV_CLR", "", 0, 1, 1,
       "Preview: clearance mode flies max(h_cmd above the mean, H_MIN + PV_CLR_K Hs_r above "
       "the surface shaped by PV_CLR_WC) (1), or ndoab-lift's clearance step (0)",
       integer=True),
    _P("PV_CLR_WC", "rad/s", 0.1, 50.0, 2.0,
       "Preview, clearance mode: the shaping of the surface the floor is above (as PV_WC)"),
    _P("PV_CLR_K", "", 0.0, 5.0, 1.75,
       "Preview, clearance mode: the floor's margin in Hs_r, the significant height of the "
       "predicted waves the PV_CLR_WC shaping leaves out (as HGT_CLR_K for Hs_est)"),
)


@njit(cache=True)
def ndoab_preview_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    """One step (module doc); ``s.ndoab_preview.att`` the frame's state, ``s.pv`` the sea."""
    att = s.ndoab_preview.att
    pv = c.pv
    m = s.pv
    t, xm = x.t_s, x.x_m
    clr = c.mode == 2 and pv.clr != 0.0 and not s.fs.active
    ok = (c.mode == 0 or clr) and m.valid and math.isfinite(xm) and math.isfinite(x.h_cal_m)
    ok = ok and inside_zone(m, t)
    if not ok:  # ndoab-lift's step; its u_c kept, the preview's columns NaN and off
        lift_step(c, s, att, x, out, True)
        out.extra[4] = math.nan
        out.extra[5] = math.nan
        out.extra[6] = math.nan
        out.extra[7] = 0.0
        out.n_extra = 8
        return
    u_gs = m.u_m_s
    wc = pv.clr_wc if clr else pv.wc
    # the predicted surface here as fitted (p0, recorded) and shaped (s0, its rate s1)
    p0, s0, s1, _, _, _, _ = surface_jets_both_rec(m, t, xm, u_gs, wc)
    lead = pv.lead
    _, _, a2, a3, a4, _ = surface_jets_rec(m, t + lead, xm + u_gs * lead, u_gs, wc)
    fwd = 1.0  # the surface's rate, acceleration and lead as feed-forward (0: level flight)
    if clr:  # the higher of h_cmd above the mean and the floor above eta_s (module doc)
        floor = c.h_min_m + pv.clr_k * residual_hs_rec(m, t, u_gs, wc)
        level = mean_level_rec(m, t) + x.h_cmd_m - s0  # h_cmd above the mean, above eta_s
        if level > floor:  # h_cmd's rates (or 0 on HGT_CLR_K's floor: _core)
            x.h_d_m, fwd = level, 0.0
        else:
            x.h_d_m, x.hdot_d_m_s, x.hddot_d_m_s2 = floor, 0.0, 0.0
    fr = attitude_frame(c, att, x)
    inv_m = 1.0 / c.mass_kg
    f0 = (fr.thrust_prev_n * math.sin(x.theta_rad) - fr.drag_n * math.sin(x.gamma_rad)) * inv_m \
        - G_M_S2
    u_applied = fr.lift_n * math.cos(x.gamma_rad) * inv_m
    g = c.lift
    # the inertial channel: h_cal'' = f0 + u + d, the path h_cmd above the shaped surface
    hdot_cal = x.v_m_s * math.sin(x.gamma_rad)
    acc_ff = fwd * clip(a2, -pv.acc_max, pv.acc_max)
    e_h = x.h_d_m + s0 - x.h_cal_m
    e_2u = hdot_cal - (x.hdot_d_m_s + fwd * s1) - g.k1 * e_h
    ndo = s.ndoab_preview.ndo
    if ndo.on and not math.isfinite(ndo.z):
        ndo.on = False
    gain = ndo_gain(g.l0, g.kh, g.khd, e_h, hdot_cal)
    d_hat = ndo_estimate(ndo, gain, hdot_cal)
    ndo_advance(ndo, gain, hdot_cal, f0, 1.0, u_applied, x.dt_s)
    d_hat *= gust_fade(c, att)  # LIFT_GUST_LO/HI, as ndoab-lift's
    u_c = backstepping_u(f0, 1.0, e_h, e_2u, x.hddot_d_m_s2 + acc_ff, d_hat, g.k1, g.k3)
    alpha_c = alpha_for_lift(c, u_c, x.v_m_s, x.gamma_rad)
    qs_cos = 0.5 * c.rho_kg_m3 * c.area_m2 * x.v_m_s * x.v_m_s * math.cos(x.gamma_rad)
    lead_rad = 0.0
    if qs_cos > 1e-6 and abs(a2) < pv.acc_max:  # the filter's lag undone (module doc)
        k_alpha = c.mass_kg / (qs_cos * c.cl_alpha)
        w = c.att.filt_w
        tau1, tau2 = 2.0 * c.att.filt_z / w, 1.0 / (w * w)
        # theta_ff = alpha_ff + gamma_ff: alpha_ff' = k_alpha (jerk), gamma_ff' = acc / V
        lead_rad = fwd * pv.inv * (k_alpha * (tau1 * a3 + tau2 * a4)
                                   + (tau1 * a2 + tau2 * a3) / x.v_m_s)
    theta_c = envelope_pitch(c, x, alpha_c + lead_rad + x.gamma_rad)
    thrust = speed_hold(c, att, x, fr)
    out.extra[3] = u_c
    out.extra[4] = p0
    out.extra[5] = s0
    out.extra[6] = acc_ff
    out.extra[7] = 1.0
    attitude_finish(c, att, x, fr, theta_c, thrust, e_h, e_2u,
                    0.5 * (e_h * e_h + e_2u * e_2u), d_hat, gain, 5, out)


@register
class NdoabPreview(AttitudeLaw):
    name = "ndoab-preview"
    number = 11
    summary = ("ndoab-lift with a preview: the reference above the predicted surface "
               "(forward-looking sensor, --preview), its acceleration as feed-forward, the "
               "NDO on the residual")
    params = PREVIEW_PARAMS
    reads = LIFT_PARAMS + ATTITUDE_PARAMS
    own_fields = ("u_c_m_s2", "eta_pred_m", "eta_shaped_m", "acc_ff_m_s2", "preview_on")
    own_state = (("ndo", NDO_STATE),)
    restarts = ("ndo",)
    step = ndoab_preview_step
