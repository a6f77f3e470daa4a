"""``bs``: backstepping thrust without any disturbance estimate (Eq. 12 with d = 0; step:
``autopilot.laws._core.thrust_law_step``)."""

from __future__ import annotations

from autopilot.laws import _core, register
from autopilot.laws.base import ThrustLaw


@register
class Bs(ThrustLaw):
    name = "bs"
    number = _core.LAW_BS
    summary = "backstepping without any disturbance estimate (Eq. 12 with d = 0)"
