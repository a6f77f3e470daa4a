"""``bs``: backstepping thrust without any disturbance estimate (Eq. 12 with d = 0), in the
paper's structure (``autopilot.laws._thrust``)."""

from __future__ import annotations

from autopilot.laws import register
from autopilot.laws._shared import Rec, backstepping_u
from autopilot.laws._thrust import thrust_applied, thrust_finish, thrust_frame
from autopilot.laws.base import ThrustLaw
from autopilot.laws.kit import njit


@njit(cache=True)
def bs_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    fr = thrust_frame(c, x)
    thrust = backstepping_u(fr.f_h, fr.g_h, fr.e_h, fr.e_2u, x.hddot_d_m_s2, 0.0, c.bs.a1,
                            c.bs.a3)
    thrust_finish(c, x, fr, thrust, thrust_applied(c, thrust), 0.0, 0.0, out)


@register
class Bs(ThrustLaw):
    name = "bs"
    number = 1
    summary = "backstepping without any disturbance estimate (Eq. 12 with d = 0)"
    step = bs_step
