"""An example control law, complete in one file: PD on the height error to a pitch demand,
with the attitude laws' airspeed loop on thrust (docs/adding-a-law.md).

    theta_c = theta_trim + PDH_KP e_h + PDH_KD (hdot_d - hdot),  e_h = h_d - h

kept inside the angle-of-attack envelope around the measured flight-path angle, then the
shared command filter and the pitch law of Eq. 13 (``AttitudeLaw``'s frame). It keeps no
state of its own and reports one value, the PD term.

seaskim does not register it: install it as a package of your own whose entry point in the
group ``seaskim.laws`` names this module, e.g. in its pyproject.toml

    [project.entry-points."seaskim.laws"]
    pd-height = "example_law"

and fly it with ``gcs fly --controller pd-height`` or ``gcs sim --controller pd-height``; its
parameters (PDH_KP, PDH_KD) are the vehicle's like any other (``gcs param set PDH_KP 0.1``).
"""

from __future__ import annotations

from autopilot.laws.kit import (
    AttitudeLaw,
    Param,
    Rec,
    attitude_finish,
    attitude_frame,
    envelope_pitch,
    njit,
    register,
    speed_hold,
)


@njit(cache=True)
def pd_height_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    """One step: ``c`` the configuration (its gains in ``c.pdh``), ``s`` the state (this
    law's frame state in ``s.pd_height.att``), ``x`` the inputs as the law flies them,
    ``out`` the command and debug record."""
    att = s.pd_height.att
    fr = attitude_frame(c, att, x)  # the model at the measured state
    e_h = x.h_d_m - x.h_m
    edot = x.hdot_d_m_s - x.hdot_m_s
    pd_rad = c.pdh.kp * e_h + c.pdh.kd * edot
    out.extra[3] = pd_rad  # own_fields[0]
    thrust = speed_hold(c, att, x, fr)  # the shared airspeed loop
    attitude_finish(c, att, x, fr, envelope_pitch(c, x, c.theta_d_rad + pd_rad), thrust,
                    e_h, -edot, 0.5 * (e_h * e_h + edot * edot), 0.0, 0.0, 1, out)


@register
class PdHeight(AttitudeLaw):
    name = "pd-height"
    summary = "PD on height to a pitch demand (inside the AoA envelope), thrust on speed"
    params = (
        Param("PDH_KP", "rad/m", 0.0, 1.0, 0.06, "PD-height proportional gain, pitch per m"),
        Param("PDH_KD", "rad s/m", 0.0, 1.0, 0.03, "PD-height derivative gain on hdot_d - hdot"),
    )
    own_fields = ("pd_rad",)
    step = pd_height_step
