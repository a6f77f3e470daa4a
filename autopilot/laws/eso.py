"""``eso``: backstepping thrust with an extended-state-observer estimate.

x1hat_dot = x2hat + beta1 |e|^0.5 sgn(e), x2hat_dot = x3hat + f_h + g_hT T + beta2 e,
x3hat_dot = beta3 e, e = h - x1hat (paper Sec. 6); d_hat = x3hat. The observer starts at
(h, hdot, 0) and is advanced with the applied thrust (step:
``autopilot.laws._core.thrust_law_step``).
"""

from __future__ import annotations

from types import MappingProxyType

from autopilot.laws import _core, register
from autopilot.laws.base import ThrustLaw
from autopilot.paramdef import Param


@register
class Eso(ThrustLaw):
    name = "eso"
    number = _core.LAW_ESO
    summary = ("backstepping thrust with an extended-state-observer estimate "
               "(x1hat_dot = x2hat + beta1 |e|^0.5 sgn(e), paper Sec. 6)")
    params = (
        Param("ESO_B1", "m^0.5/s", 0.0, 1000, 6.0, "ESO beta1 on |e|^0.5 sgn(e)"),
        Param("ESO_B2", "1/s^2", 0.0, 1000, 12.0, "ESO beta2 (linear, x2 equation)"),
        Param("ESO_B3", "1/s^3", 0.0, 1000, 8.0, "ESO beta3 (linear, disturbance state)"),
    )
    slots = MappingProxyType({"ESO_B1": _core.G_ESO_B1, "ESO_B2": _core.G_ESO_B2,
                              "ESO_B3": _core.G_ESO_B3})
    b1: float
    b2: float
    b3: float
