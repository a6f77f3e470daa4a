"""``smc``: sliding-mode thrust law using the NDO's estimate (Eq. 15 / 20):

    T = (hddot_d - f_h - d_hat + lambda edot + K sat(s / phi) + Ks s) / g_hT,
    s = edot + lambda e_h  (sat = tanh; sign for phi = 0)

(step: ``autopilot.laws._core.thrust_law_step``).
"""

from __future__ import annotations

from types import MappingProxyType

from autopilot.laws import _core, register
from autopilot.laws.base import ThrustLaw
from autopilot.paramdef import Param


@register
class Smc(ThrustLaw):
    name = "smc"
    number = _core.LAW_SMC
    summary = "sliding-mode thrust law using the NDO estimate"
    params = (
        Param("SMC_LAM", "1/s", 0.01, 100, 2.0,
              "SMC sliding-surface slope lambda (s = edot + lambda e)"),
        Param("SMC_K", "m/s^2", 0.0, 100, 1.0, "SMC switching gain"),
        Param("SMC_KS", "1/s", 0.0, 100, 2.0, "SMC proportional reaching gain on s"),
        Param("SMC_PHI", "m/s", 0.0, 10, 0.05, "SMC boundary layer width (0 = pure sign)"),
    )
    slots = MappingProxyType({"SMC_LAM": _core.G_SMC_LAM, "SMC_K": _core.G_SMC_K,
                              "SMC_KS": _core.G_SMC_KS, "SMC_PHI": _core.G_SMC_PHI})
    lam: float
    k: float
    ks: float
    phi: float
