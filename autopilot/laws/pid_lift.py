"""``pid-lift``: classic altitude hold. PID on the height error to a pitch demand around the
trim pitch; thrust holds airspeed (the attitude laws' airspeed loop, so a comparison with
``ndoab-lift`` isolates the height law):

    theta_c = theta_trim + Kp e_h + Ki int(e_h) + Kd (hdot_d - hdot)

kept inside the angle-of-attack envelope around the measured gamma, then the shared command
filter and Eq. 13 (the frame: ``autopilot.laws._attitude``). Gains:
docs/paper-notes.md.
"""

from __future__ import annotations

from autopilot.laws import register
from autopilot.laws._attitude import (
    AttitudeLaw,
    attitude_finish,
    attitude_frame,
    envelope_pitch,
    speed_hold,
)
from autopilot.laws._shared import Rec, clip
from autopilot.laws.kit import njit
from autopilot.paramdef import Param


@njit(cache=True)
def pid_lift_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    st, g, att = s.pid_lift, c.pidl, s.pid_lift.att
    fr = attitude_frame(c, att, x)
    e_h = x.h_d_m - x.h_m
    edot = x.hdot_d_m_s - x.hdot_m_s
    st.i_m_s = clip(st.i_m_s + e_h * x.dt_s, -g.imax, g.imax)
    theta_p = c.theta_d_rad + g.kp * e_h + g.ki * st.i_m_s + g.kd * edot
    out.extra[3] = st.i_m_s
    thrust = speed_hold(c, att, x, fr)
    attitude_finish(c, att, x, fr, envelope_pitch(c, x, theta_p), thrust, e_h, -edot,
                    0.5 * (e_h * e_h + edot * edot), 0.0, 0.0, 1, out)


@register
class PidLift(AttitudeLaw):
    name = "pid-lift"
    number = 10
    summary = "PID on height to a pitch demand (inside the AoA envelope), thrust on speed"
    params = (
        Param("PIDL_KP", "rad/m", 0.0, 1.0, 0.06, "PID-lift proportional gain, pitch per m"),
        Param("PIDL_KI", "rad/(m s)", 0.0, 1.0, 0.01, "PID-lift integral gain"),
        Param("PIDL_KD", "rad s/m", 0.0, 1.0, 0.03, "PID-lift derivative gain on hdot_d - hdot"),
        Param("PIDL_IMAX", "m s", 0.0, 1000, 20.0, "PID-lift integrator clamp |int e_h dt|"),
    )
    own_fields = ("int_e_h_m_s",)
    own_state = (("i_m_s", 0.0),)  # int e_h dt
    step = pid_lift_step
