"""Height through lift with the NDO (realistic-sea-skimming section 4) and without it.

- ``ndoab-lift``: backstepping on the height channel hddot = f0 + u + d with the lift
  acceleration u = L cos(gamma) / m as the input (G = 1 in Eq. 21),

      u_c = -f0 + hddot_d - d_hat - k1 (k1 e_h + e_2u) + e_h - k3 e_2u,
      f0 = (T sin(theta) - D sin(gamma)) / m - g,

  d_hat from the NDO of Eq. 15 on this channel (f = f0, g = 1, U = the applied lift
  acceleration) with the quasi-adaptive gain of Eq. 20 (its own LIFT_L0/KH/KHD); u_c inverted
  to alpha_c within the envelope, theta_c = alpha_c + gamma, then the shared command filter,
  Eq. 13 on theta_f and the airspeed loop (``autopilot.laws._attitude``).
- ``bs-lift``: the same with d_hat = 0 (so the NDO's contribution is measurable).

The applied lift U and f0 are **computed from the model with the measured state** (V, gamma,
theta: alpha = theta - gamma) and the thrust the law commanded over the last step (after
saturation); no accelerometer is used. Step: ``autopilot.laws._core.attitude_law_step``.
Gains: docs/paper-notes.md.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from autopilot.laws import _core, register
from autopilot.laws._attitude import ATTITUDE_PARAMS, AttitudeLaw
from autopilot.laws.base import OperatingPoint
from autopilot.paramdef import Param

_P = Param
LIFT_PARAMS: tuple[Param, ...] = (
    _P("LIFT_K1", "1/s", 0.01, 100, 1.5, "Lift-law height position gain k1 (section 4)"),
    _P("LIFT_K3", "1/s", 0.01, 100, 2.5, "Lift-law height rate gain k3 (section 4)"),
    _P("LIFT_L0", "1/s", 0.0, 100, 20.0, "Lift-channel NDO gain upper bound L0 (Eq. 20)"),
    _P("LIFT_KH", "1/m", 0.0, 10, 0.0, "Lift-channel NDO quasi-adaptive Kh on |e_h| (Eq. 20)"),
    _P("LIFT_KHD", "s/m", 0.0, 10, 0.0,
       "Lift-channel NDO quasi-adaptive Khd on |hdot| (Eq. 20)"),
)
"""The lift laws' own rows (read by both; declared once, on ``ndoab-lift``)."""


@register
class NdoabLift(AttitudeLaw):
    name = "ndoab-lift"
    number = _core.LAW_NDOAB_LIFT
    summary = ("height through lift: backstepping on the lift acceleration with the NDO "
               "(Eq. 15/20), alpha_c -> theta_c, Eq. 13, thrust holds airspeed")
    params = LIFT_PARAMS + ATTITUDE_PARAMS
    own_fields = ("u_c_m_s2", "u_applied_m_s2", "f0_m_s2", "alpha_c_rad")

    def configure(self, p: Mapping[str, float], op: OperatingPoint, g: np.ndarray) -> None:
        super().configure(p, op, g)
        self.k1, self.k3 = p["LIFT_K1"], p["LIFT_K3"]
        self.l0, self.kh, self.khd = p["LIFT_L0"], p["LIFT_KH"], p["LIFT_KHD"]
        g[_core.G_LIFT_K1], g[_core.G_LIFT_K3] = self.k1, self.k3
        g[_core.G_LIFT_L0], g[_core.G_LIFT_KH], g[_core.G_LIFT_KHD] = self.l0, self.kh, self.khd


@register
class BsLift(NdoabLift):
    name = "bs-lift"
    number = _core.LAW_BS_LIFT
    summary = "the same height-through-lift law without the NDO (d_hat = 0)"
    params = ()
