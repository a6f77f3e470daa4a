"""``pid``: PID on the height error around the trim thrust, scaled by m / sin(theta_trim):

    T = T_trim + (Kp e_h + Ki int(e_h) + Kd edot) m / sin(theta_trim)

(integral clamped to +-PID_IMAX; step: ``autopilot.laws._core.thrust_law_step``).
"""

from __future__ import annotations

from types import MappingProxyType

from autopilot.laws import _core, register
from autopilot.laws.base import ThrustLaw
from autopilot.paramdef import Param


@register
class Pid(ThrustLaw):
    name = "pid"
    number = _core.LAW_PID
    summary = "PID on height error around the trim thrust, scaled by m / sin(theta_trim)"
    params = (
        Param("PID_KP", "1/s^2", 0.0, 100, 4.0, "PID proportional gain on height error"),
        Param("PID_KI", "1/s^3", 0.0, 100, 0.5, "PID integral gain on height error"),
        Param("PID_KD", "1/s", 0.0, 100, 4.0, "PID derivative gain on height-rate error"),
        Param("PID_IMAX", "m s", 0.0, 1000, 50.0, "PID integrator clamp |int e dt|"),
    )
    slots = MappingProxyType({"PID_KP": _core.G_PID_KP, "PID_KI": _core.G_PID_KI,
                              "PID_KD": _core.G_PID_KD, "PID_IMAX": _core.G_PID_IMAX})
    kp: float
    ki: float
    kd: float
    imax: float
