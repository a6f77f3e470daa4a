"""``ndi``: nonlinear dynamic inversion with linear desired dynamics, no estimate:
T = (hddot_d - f_h + Kd edot + Kp e_h) / g_hT, in the paper's structure
(``autopilot.laws._thrust``).
"""

from __future__ import annotations

from autopilot.laws import register
from autopilot.laws._shared import Rec
from autopilot.laws._thrust import thrust_applied, thrust_finish, thrust_frame
from autopilot.laws.base import ThrustLaw
from autopilot.laws.kit import njit
from autopilot.paramdef import Param


@njit(cache=True)
def ndi_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    fr = thrust_frame(c, x)
    thrust = (x.hddot_d_m_s2 - fr.f_h + c.ndi.kd * fr.edot + c.ndi.kp * fr.e_h) / fr.g_h
    thrust_finish(c, x, fr, thrust, thrust_applied(c, thrust), 0.0, 0.0, out)


@register
class Ndi(ThrustLaw):
    name = "ndi"
    number = 4
    summary = "nonlinear dynamic inversion with linear desired dynamics, no estimate"
    params = (
        Param("NDI_KP", "1/s^2", 0.0, 100, 12.0, "NDI proportional gain of the desired dynamics"),
        Param("NDI_KD", "1/s", 0.0, 100, 8.0, "NDI derivative gain of the desired dynamics"),
    )
    step = ndi_step
