"""``ndi``: nonlinear dynamic inversion with linear desired dynamics, no estimate:
T = (hddot_d - f_h + Kd edot + Kp e_h) / g_hT (step: ``autopilot.laws._core.thrust_law_step``).
"""

from __future__ import annotations

from types import MappingProxyType

from autopilot.laws import _core, register
from autopilot.laws.base import ThrustLaw
from autopilot.paramdef import Param


@register
class Ndi(ThrustLaw):
    name = "ndi"
    number = _core.LAW_NDI
    summary = "nonlinear dynamic inversion with linear desired dynamics, no estimate"
    params = (
        Param("NDI_KP", "1/s^2", 0.0, 100, 12.0, "NDI proportional gain of the desired dynamics"),
        Param("NDI_KD", "1/s", 0.0, 100, 8.0, "NDI derivative gain of the desired dynamics"),
    )
    slots = MappingProxyType({"NDI_KP": _core.G_NDI_KP, "NDI_KD": _core.G_NDI_KD})
    kp: float
    kd: float
