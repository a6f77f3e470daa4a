"""The parts the height-through-attitude laws share (``ndoab-lift``, ``bs-lift``, ``tecs``,
``pid-lift``; realistic-sea-skimming section 4): their parameter rows and configuration.

These laws make height with the wing (pitch, hence angle of attack, hence lift) and hold
airspeed with thrust. Each of them computes a pitch demand ``theta_c`` (its own height law)
and a thrust (the airspeed loop, or its own); the frame
(``autopilot.laws._core.attitude_law_step``) does the rest: the second-order command filter
(``_core.command_filter``: theta_f and its two derivatives), the pitch law of Eq. 13 tracking
theta_f (``_core.pitch_law``), the airspeed loop (``_core.speed_hold``), saturation and the
debug record.

A leading underscore keeps the registry from looking for a law here. Pure computation on
floats: no I/O, no clock (style rule 1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from autopilot.laws import _core
from autopilot.laws.base import Law, OperatingPoint
from autopilot.paramdef import Param
from seaskim.envelope import EnvelopeLimits

_ENV = EnvelopeLimits()
_P = Param

ATTITUDE_PARAMS: tuple[Param, ...] = (
    _P("ATT_FILT_W", "rad/s", 1.0, 100.0, 15.0,
       "Pitch command filter natural frequency (2nd order; lift laws, TECS, PID-lift)"),
    _P("ATT_FILT_Z", "", 0.3, 2.0, 1.0, "Pitch command filter damping ratio"),
    _P("ATT_A2", "1/s", 0.01, 100, 8.0,
       "Pitch-loop alpha2 of Eq. 13 for the attitude laws (tracks theta_f)"),
    _P("ATT_A4", "1/s", 0.01, 100, 20.0, "Pitch-loop alpha4 of Eq. 13 for the attitude laws"),
    _P("ATT_AMIN", "deg", -10.0, 0.0, round(math.degrees(_ENV.alpha_min_rad), 9),
       "Lowest commanded angle of attack (envelope, seaskim.envelope)"),
    _P("ATT_AMAX", "deg", 1.0, 15.0, round(math.degrees(_ENV.alpha_max_rad), 9),
       "Highest commanded angle of attack (envelope, seaskim.envelope)"),
    _P("SPD_KV", "1/s", 0.0, 20.0, 1.0, "Airspeed loop proportional gain kV (thrust)"),
    _P("SPD_KI", "1/s^2", 0.0, 20.0, 0.2, "Airspeed loop integral gain kI (thrust)"),
    _P("SPD_IMAX", "m", 0.0, 1000.0, 50.0, "Airspeed loop integrator clamp |int(V0 - V) dt|"),
)
"""Rows read by every attitude law (declared once, on ``ndoab-lift``; the others read them)."""

class AttitudeLaw(Law):
    """Height through attitude, speed through thrust: the frame of the four attitude laws
    (step: ``_core.attitude_law_step``, one branch per law for its pitch demand).

    ``Debug.theta_d_rad`` is theta_f; ``Debug.extra`` holds :attr:`base_fields` then the
    subclass's :attr:`own_fields` (``debug_fields`` is their concatenation). Configured with
    ATTITUDE_PARAMS (angles of attack to rad) and V0 = CRUISE_SPD.
    """

    base_fields: ClassVar[tuple[str, ...]] = ("theta_c_rad", "theta_f_rad", "v_err_m_s")
    own_fields: ClassVar[tuple[str, ...]] = ()

    def __init_subclass__(cls, **kw: object) -> None:
        super().__init_subclass__(**kw)
        cls.debug_fields = cls.base_fields + cls.own_fields
        if len(cls.debug_fields) > _core.N_EXTRA_MAX:
            raise ValueError(f"{cls.__name__}: at most {_core.N_EXTRA_MAX} debug fields")

    def configure(self, p: Mapping[str, float], op: OperatingPoint, g: np.ndarray) -> None:
        super().configure(p, op, g)
        self.filt_w, self.filt_z = p["ATT_FILT_W"], p["ATT_FILT_Z"]
        self.att_a2, self.att_a4 = p["ATT_A2"], p["ATT_A4"]
        self.alpha_min = math.radians(p["ATT_AMIN"])
        self.alpha_max = math.radians(p["ATT_AMAX"])
        self.spd_kv, self.spd_ki, self.spd_imax = p["SPD_KV"], p["SPD_KI"], p["SPD_IMAX"]
        self.v0 = p["CRUISE_SPD"]
        g[_core.G_ATT_W], g[_core.G_ATT_Z] = self.filt_w, self.filt_z
        g[_core.G_ATT_A2], g[_core.G_ATT_A4] = self.att_a2, self.att_a4
        g[_core.G_ATT_AMIN], g[_core.G_ATT_AMAX] = self.alpha_min, self.alpha_max
        g[_core.G_SPD_KV], g[_core.G_SPD_KI] = self.spd_kv, self.spd_ki
        g[_core.G_SPD_IMAX], g[_core.G_V0] = self.spd_imax, self.v0
