"""The paper's law and its constant-gain variant (paper Fig. 10): backstepping thrust with the
NDO's estimate (steps: ``autopilot.laws._core.thrust_law_step``).

- ``ndoab``: Eq. 21 with d_hat from the NDO of Eq. 15 and the quasi-adaptive L of Eq. 20
- ``ldo``:   the same with a constant observer gain L = L0
"""

from __future__ import annotations

from autopilot.laws import _core, register
from autopilot.laws.base import ThrustLaw


@register
class Ndoab(ThrustLaw):
    name = "ndoab"
    number = _core.LAW_NDOAB
    summary = "backstepping thrust (Eq. 21) with the NDO of Eq. 15, quasi-adaptive L (Eq. 20)"


@register
class Ldo(Ndoab):
    name = "ldo"
    number = _core.LAW_LDO
    summary = "the same with a constant observer gain L = L0 (paper Fig. 10)"
