"""``eso``: backstepping thrust with an extended-state-observer estimate.

x1hat_dot = x2hat + beta1 |e|^0.5 sgn(e), x2hat_dot = x3hat + f_h + g_hT T + beta2 e,
x3hat_dot = beta3 e, e = h - x1hat (paper Sec. 6); d_hat = x3hat. The observer starts at
(h, hdot, 0) and is advanced with the applied thrust; in the paper's structure
(``autopilot.laws._thrust``).
"""

from __future__ import annotations

import math

from autopilot.laws import register
from autopilot.laws._shared import Rec, backstepping_u
from autopilot.laws._thrust import thrust_applied, thrust_finish, thrust_frame
from autopilot.laws.base import ThrustLaw
from autopilot.laws.kit import njit
from autopilot.paramdef import Param


@njit(cache=True)
def eso_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    fr = thrust_frame(c, x)
    o, g = s.eso, c.eso
    if not o.on:
        o.x1 = x.h_m
        o.x2 = x.hdot_m_s
        o.x3 = 0.0
        o.on = True
    d_hat = o.x3
    thrust = backstepping_u(fr.f_h, fr.g_h, fr.e_h, fr.e_2u, x.hddot_d_m_s2, d_hat, c.bs.a1,
                            c.bs.a3)
    applied = thrust_applied(c, thrust)
    x1, x2, x3 = o.x1, o.x2, o.x3  # advanced with the applied thrust
    err = x.h_m - x1
    o.x1 = x1 + x.dt_s * (x2 + g.b1 * math.copysign(math.sqrt(abs(err)), err))
    o.x2 = x2 + x.dt_s * (x3 + fr.f_h + fr.g_h * applied + g.b2 * err)
    o.x3 = x3 + x.dt_s * (g.b3 * err)
    thrust_finish(c, x, fr, thrust, applied, d_hat, 0.0, out)


@register
class Eso(ThrustLaw):
    name = "eso"
    number = 5
    summary = ("backstepping thrust with an extended-state-observer estimate "
               "(x1hat_dot = x2hat + beta1 |e|^0.5 sgn(e), paper Sec. 6)")
    params = (
        Param("ESO_B1", "m^0.5/s", 0.0, 1000, 6.0, "ESO beta1 on |e|^0.5 sgn(e)"),
        Param("ESO_B2", "1/s^2", 0.0, 1000, 12.0, "ESO beta2 (linear, x2 equation)"),
        Param("ESO_B3", "1/s^3", 0.0, 1000, 8.0, "ESO beta3 (linear, disturbance state)"),
    )
    state = (("x1", 0.0), ("x2", 0.0), ("x3", 0.0), ("on", False))  # x1hat, x2hat, x3hat
    step = eso_step
