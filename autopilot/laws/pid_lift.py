"""``pid-lift``: classic altitude hold. PID on the height error to a pitch demand around the
trim pitch; thrust holds airspeed (the attitude laws' airspeed loop, so a comparison with
``ndoab-lift`` isolates the height law):

    theta_c = theta_trim + Kp e_h + Ki int(e_h) + Kd (hdot_d - hdot)

kept inside the angle-of-attack envelope around the measured gamma, then the shared command
filter and Eq. 13 (step: ``autopilot.laws._core.attitude_law_step``). Gains:
docs/paper-notes.md.
"""

from __future__ import annotations

from types import MappingProxyType

from autopilot.laws import _core, register
from autopilot.laws._attitude import AttitudeLaw
from autopilot.paramdef import Param


@register
class PidLift(AttitudeLaw):
    name = "pid-lift"
    number = _core.LAW_PID_LIFT
    summary = "PID on height to a pitch demand (inside the AoA envelope), thrust on speed"
    params = (
        Param("PIDL_KP", "rad/m", 0.0, 1.0, 0.06, "PID-lift proportional gain, pitch per m"),
        Param("PIDL_KI", "rad/(m s)", 0.0, 1.0, 0.01, "PID-lift integral gain"),
        Param("PIDL_KD", "rad s/m", 0.0, 1.0, 0.03, "PID-lift derivative gain on hdot_d - hdot"),
        Param("PIDL_IMAX", "m s", 0.0, 1000, 20.0, "PID-lift integrator clamp |int e_h dt|"),
    )
    own_fields = ("int_e_h_m_s",)
    slots = MappingProxyType({"PIDL_KP": _core.G_PIDL_KP, "PIDL_KI": _core.G_PIDL_KI,
                              "PIDL_KD": _core.G_PIDL_KD, "PIDL_IMAX": _core.G_PIDL_IMAX})
    kp: float
    ki: float
    kd: float
    imax: float
