"""``smc``: sliding-mode thrust law using the NDO's estimate (Eq. 15 / 20):

    T = (hddot_d - f_h - d_hat + lambda edot + K sat(s / phi) + Ks s) / g_hT,
    s = edot + lambda e_h  (sat = tanh; sign for phi = 0)

in the paper's structure (``autopilot.laws._thrust``).
"""

from __future__ import annotations

import math

from autopilot.laws import register
from autopilot.laws._shared import Rec, ndo_advance, ndo_estimate, ndo_gain
from autopilot.laws._thrust import thrust_applied, thrust_finish, thrust_frame
from autopilot.laws.base import ThrustLaw
from autopilot.laws.kit import njit
from autopilot.paramdef import Param


@njit(cache=True)
def smc_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    fr = thrust_frame(c, x)
    gain = ndo_gain(c.ndo.l0, c.ndo.kh, c.ndo.khd, fr.e_h, x.hdot_m_s)
    d_hat = ndo_estimate(s.ndo, gain, x.hdot_m_s)
    g = c.smc
    surf = fr.edot + g.lam * fr.e_h
    switch = math.tanh(surf / g.phi) if g.phi > 0.0 else math.copysign(1.0, surf)
    thrust = (x.hddot_d_m_s2 - fr.f_h - d_hat + g.lam * fr.edot + g.k * switch
              + g.ks * surf) / fr.g_h
    applied = thrust_applied(c, thrust)
    ndo_advance(s.ndo, gain, x.hdot_m_s, fr.f_h, fr.g_h, applied, x.dt_s)
    thrust_finish(c, x, fr, thrust, applied, d_hat, gain, out)


@register
class Smc(ThrustLaw):
    name = "smc"
    number = 3
    summary = "sliding-mode thrust law using the NDO estimate"
    params = (
        Param("SMC_LAM", "1/s", 0.01, 100, 2.0,
              "SMC sliding-surface slope lambda (s = edot + lambda e)"),
        Param("SMC_K", "m/s^2", 0.0, 100, 1.0, "SMC switching gain"),
        Param("SMC_KS", "1/s", 0.0, 100, 2.0, "SMC proportional reaching gain on s"),
        Param("SMC_PHI", "m/s", 0.0, 10, 0.05, "SMC boundary layer width (0 = pure sign)"),
    )
    step = smc_step
