"""The paper's law and its constant-gain variant (paper Fig. 10): backstepping thrust with the
NDO's estimate, in the paper's structure (``autopilot.laws._thrust``).

- ``ndoab``: Eq. 21 with d_hat from the NDO of Eq. 15 and the quasi-adaptive L of Eq. 20
- ``ldo``:   the same with a constant observer gain L = L0
"""

from __future__ import annotations

from autopilot.laws import register
from autopilot.laws._shared import Rec, backstepping_u, ndo_advance, ndo_estimate, ndo_gain
from autopilot.laws._thrust import thrust_applied, thrust_finish, thrust_frame
from autopilot.laws.base import ThrustLaw
from autopilot.laws.kit import njit


@njit(cache=True)
def ndo_backstepping(c: Rec, s: Rec, x: Rec, out: Rec, gain: float) -> None:
    """Eq. 21 with d_hat = z + L hdot (Eq. 15, x2 = hdot, observer gain ``gain``), the NDO
    then advanced one step with the thrust applied."""
    fr = thrust_frame(c, x)
    d_hat = ndo_estimate(s.ndo, gain, x.hdot_m_s)
    thrust = backstepping_u(fr.f_h, fr.g_h, fr.e_h, fr.e_2u, x.hddot_d_m_s2, d_hat, c.bs.a1,
                            c.bs.a3)
    applied = thrust_applied(c, thrust)
    ndo_advance(s.ndo, gain, x.hdot_m_s, fr.f_h, fr.g_h, applied, x.dt_s)
    thrust_finish(c, x, fr, thrust, applied, d_hat, gain, out)


@njit(cache=True)
def ndoab_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    """The quasi-adaptive gain of Eq. 20 on |e_h| and |hdot|."""
    e_h = x.h_d_m - x.h_m
    ndo_backstepping(c, s, x, out, ndo_gain(c.ndo.l0, c.ndo.kh, c.ndo.khd, e_h, x.hdot_m_s))


@njit(cache=True)
def ldo_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    """The constant gain L0."""
    ndo_backstepping(c, s, x, out, c.ndo.l0)


@register
class Ndoab(ThrustLaw):
    name = "ndoab"
    number = 0
    summary = "backstepping thrust (Eq. 21) with the NDO of Eq. 15, quasi-adaptive L (Eq. 20)"
    step = ndoab_step


@register
class Ldo(ThrustLaw):
    name = "ldo"
    number = 6
    summary = "the same with a constant observer gain L = L0 (paper Fig. 10)"
    step = ldo_step
