"""``pid``: PID on the height error around the trim thrust, scaled by m / sin(theta_trim):

    T = T_trim + (Kp e_h + Ki int(e_h) + Kd edot) m / sin(theta_trim)

(integral clamped to +-PID_IMAX), in the paper's structure (``autopilot.laws._thrust``).
"""

from __future__ import annotations

import math

from autopilot.laws import register
from autopilot.laws._shared import Rec, clip
from autopilot.laws._thrust import thrust_applied, thrust_finish, thrust_frame
from autopilot.laws.base import ThrustLaw
from autopilot.laws.kit import njit
from autopilot.paramdef import Param


@njit(cache=True)
def pid_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    fr = thrust_frame(c, x)
    g, st = c.pid, s.pid
    st.i_m_s = clip(st.i_m_s + fr.e_h * x.dt_s, -g.imax, g.imax)
    lever = math.sin(c.theta_d_rad) / c.mass_kg
    thrust = c.thrust_trim_n + (g.kp * fr.e_h + g.ki * st.i_m_s + g.kd * fr.edot) / lever
    thrust_finish(c, x, fr, thrust, thrust_applied(c, thrust), 0.0, 0.0, out)


@register
class Pid(ThrustLaw):
    name = "pid"
    number = 2
    summary = "PID on height error around the trim thrust, scaled by m / sin(theta_trim)"
    params = (
        Param("PID_KP", "1/s^2", 0.0, 100, 4.0, "PID proportional gain on height error"),
        Param("PID_KI", "1/s^3", 0.0, 100, 0.5, "PID integral gain on height error"),
        Param("PID_KD", "1/s", 0.0, 100, 4.0, "PID derivative gain on height-rate error"),
        Param("PID_IMAX", "m s", 0.0, 1000, 50.0, "PID integrator clamp |int e dt|"),
    )
    state = (("i_m_s", 0.0),)  # int e_h dt
    step = pid_step
