"""Height through lift with the NDO (realistic-sea-skimming section 4) and without it.

- ``ndoab-lift``: backstepping on the height channel hddot = f0 + u + d with the lift
  acceleration u = L cos(gamma) / m as the input (G = 1 in Eq. 21),

      u_c = -f0 + hddot_d - d_hat - k1 (k1 e_h + e_2u) + e_h - k3 e_2u,
      f0 = (T sin(theta) - D sin(gamma)) / m - g,

  d_hat from the NDO of Eq. 15 on this channel (f = f0, g = 1, U = the applied lift
  acceleration) with the quasi-adaptive gain of Eq. 20 (its own LIFT_L0/KH/KHD); u_c inverted
  to alpha_c within the envelope, theta_c = alpha_c + gamma, then the shared command filter,
  Eq. 13 on theta_f and the airspeed loop (the frame: ``autopilot.laws._attitude``).
- ``bs-lift``: the same with d_hat = 0 (so the NDO's contribution is measurable).

The applied lift U and f0 are **computed from the model with the measured state** (V, gamma,
theta: alpha = theta - gamma) and the thrust the law commanded over the last step (after
saturation); no accelerometer is used.
Gains: docs/paper-notes.md.
"""

from __future__ import annotations

import math

from autopilot.laws import register
from autopilot.laws._attitude import (
    ATTITUDE_PARAMS,
    AttitudeLaw,
    alpha_for_lift,
    attitude_finish,
    attitude_frame,
    gust_rms,
    speed_hold,
)
from autopilot.laws._shared import Rec, backstepping_u, ndo_advance, ndo_estimate, ndo_gain
from autopilot.laws.kit import njit
from autopilot.paramdef import Param
from seaskim.airframe import G_M_S2

_P = Param
LIFT_PARAMS: tuple[Param, ...] = (
    _P("LIFT_K1", "1/s", 0.01, 100, 1.5, "Lift-law height position gain k1 (section 4)"),
    _P("LIFT_K3", "1/s", 0.01, 100, 2.5, "Lift-law height rate gain k3 (section 4)"),
    _P("LIFT_L0", "1/s", 0.0, 100, 20.0, "Lift-channel NDO gain upper bound L0 (Eq. 20)"),
    _P("LIFT_KH", "1/m", 0.0, 10, 0.0, "Lift-channel NDO quasi-adaptive Kh on |e_h| (Eq. 20)"),
    _P("LIFT_KHD", "s/m", 0.0, 10, 0.0,
       "Lift-channel NDO quasi-adaptive Khd on |hdot| (Eq. 20)"),
    _P("LIFT_GUST_LO", "m/s", 0.0, 20.0, 0.0,
       "NDO gust fade: up to this measured airspeed-gust RMS the whole NDO estimate is fed "
       "forward"),
    _P("LIFT_GUST_HI", "m/s", 0.0, 20.0, 0.0,
       "NDO gust fade: at and above this gust RMS no NDO estimate is fed forward, linear "
       "between (0: no fade)"),
)
"""The lift laws' own rows (read by both; declared once, on ``ndoab-lift``): ``c.lift``."""


@njit(cache=True)
def gust_fade(c: Rec, att: Rec) -> float:
    """The fraction of the NDO's estimate fed forward in turbulence (docs/paper-notes.md
    41), from the airspeed gusts' RMS s the speed loop measures (:func:`gust_rms`):

        1 for s <= LIFT_GUST_LO,  (LIFT_GUST_HI - s) / (LIFT_GUST_HI - LIFT_GUST_LO) between,
        0 for s >= LIFT_GUST_HI;  1 always with LIFT_GUST_HI 0 (the default);
        LIFT_GUST_LO >= LIFT_GUST_HI > 0 is a step from 1 to 0 at LIFT_GUST_LO.

    The observer runs on at its own gain; the law feeds forward this fraction of d_hat. Gust
    lift is a disturbance the NDO sees but the pitch loop cannot cancel in time: fed forward
    through the command filter and the pitch loop, as late as the gust's correlation time,
    its estimate adds height error where it should remove it."""
    hi = c.lift.gust_hi
    if not hi > 0.0:
        return 1.0
    lo = c.lift.gust_lo
    s = gust_rms(att)
    if s <= lo:
        return 1.0
    if s >= hi or not hi > lo:
        return 0.0
    return (hi - s) / (hi - lo)


@njit(cache=True)
def lift_step(c: Rec, s: Rec, att: Rec, x: Rec, out: Rec, with_ndo: bool) -> None:
    """Backstepping on hddot = f0 + u + d with u = L cos(gamma) / m (G = 1 in Eq. 21), d_hat
    from the lift-channel NDO (``with_ndo``) or 0; ``att`` the law's frame state."""
    fr = attitude_frame(c, att, x)
    inv_m = 1.0 / c.mass_kg
    f0 = (fr.thrust_prev_n * math.sin(x.theta_rad) - fr.drag_n * math.sin(x.gamma_rad)) * inv_m \
        - G_M_S2
    u_applied = fr.lift_n * math.cos(x.gamma_rad) * inv_m
    g = c.lift
    e_h = x.h_d_m - x.h_m
    e_2u = x.hdot_m_s - x.hdot_d_m_s - g.k1 * e_h
    d_hat = 0.0
    gain = 0.0
    if with_ndo:  # d_hat = z + L hdot, d_hat(0) = 0
        ndo = s.ndo
        if ndo.on and not math.isfinite(ndo.z):
            ndo.on = False  # a non-finite state (absurd inputs) restarts the observer
        gain = ndo_gain(g.l0, g.kh, g.khd, e_h, x.hdot_m_s)
        d_hat = ndo_estimate(ndo, gain, x.hdot_m_s)
        # Eq. 15, one Euler step with the lift acceleration applied over this step
        ndo_advance(ndo, gain, x.hdot_m_s, f0, 1.0, u_applied, x.dt_s)
        d_hat *= gust_fade(c, att)  # the observer runs on; what is fed forward fades
    u_c = backstepping_u(f0, 1.0, e_h, e_2u, x.hddot_d_m_s2, d_hat, g.k1, g.k3)
    alpha_c = alpha_for_lift(c, u_c, x.v_m_s, x.gamma_rad)
    thrust = speed_hold(c, att, x, fr)
    out.extra[3] = u_c
    out.extra[4] = u_applied
    out.extra[5] = f0
    out.extra[6] = alpha_c
    attitude_finish(c, att, x, fr, alpha_c + x.gamma_rad, thrust, e_h, e_2u,
                    0.5 * (e_h * e_h + e_2u * e_2u), d_hat, gain, 4, out)


@njit(cache=True)
def ndoab_lift_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    lift_step(c, s, s.ndoab_lift.att, x, out, True)


@njit(cache=True)
def bs_lift_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    lift_step(c, s, s.bs_lift.att, x, out, False)


@register
class NdoabLift(AttitudeLaw):
    name = "ndoab-lift"
    number = 7
    summary = ("height through lift: backstepping on the lift acceleration with the NDO "
               "(Eq. 15/20), alpha_c -> theta_c, Eq. 13, thrust holds airspeed")
    params = LIFT_PARAMS + ATTITUDE_PARAMS
    own_fields = ("u_c_m_s2", "u_applied_m_s2", "f0_m_s2", "alpha_c_rad")
    restarts = ("ndo",)
    step = ndoab_lift_step


@register
class BsLift(AttitudeLaw):
    name = "bs-lift"
    number = 8
    summary = "the same height-through-lift law without the NDO (d_hat = 0)"
    reads = LIFT_PARAMS + ATTITUDE_PARAMS
    own_fields = NdoabLift.own_fields
    restarts = ("ndo",)
    step = bs_lift_step
