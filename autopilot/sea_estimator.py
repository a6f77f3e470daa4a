"""Online estimate of the sea under the aircraft from the radar and the INS (realistic-sea-
skimming section 5): the wave seen, its mean surface and its significant height.

The radar gives the height above the local surface h = h_cal - eta, the INS the inertial
height h_cal, so ``eta_raw = h_cal - h`` is the wave the radar sees (its footprint average).
Two first-order averages of it, each "expanding then exponential" (weight max(dt / tau, 1/n):
the plain mean of the first samples, then an exponential window of ``tau``, so the early
estimate is not biased towards its first sample):

- the mean surface ``eta_mean`` (window ``mean_tau_s``), and its rate
  ``(eta_raw - eta_mean) w`` (w the weight per second, 1 / tau once the window is full);
- the variance of ``eta_raw - eta_mean`` (window ``var_tau_s``), giving
  ``hs_m = 4 sqrt(var)`` (spec section 2's definition of Hs).

The equations are compiled with the controller's (``autopilot.laws._shared.sea_update``, which
the controller runs on its own state array in modes mean and clearance); this class is the
same estimator on a state of its own, for analyses and tests. Pure computation on floats: no
I/O, no clock (style rule 1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from autopilot.laws import _shared, layout


class SeaEstimate(NamedTuple):
    """One step of the estimator (m, m/s)."""

    eta_m: float
    """The wave the radar sees now, h_cal - h."""
    eta_mean_m: float
    """The estimated mean surface (inertial frame)."""
    eta_mean_rate_m_s: float
    """Its rate."""
    hs_m: float
    """The estimated significant height, 4 std(eta)."""


@dataclass(frozen=True)
class SeaEstimatorParams:
    """Averaging windows (s) of the mean surface and of the variance."""

    mean_tau_s: float = 30.0
    var_tau_s: float = 120.0

    def __post_init__(self) -> None:
        if not (self.mean_tau_s > 0.0 and self.var_tau_s > 0.0):
            raise ValueError("SeaEstimatorParams: the windows must be > 0 s")


class SeaEstimator:
    """The estimator's state (see module doc); :meth:`update` once per radar sample."""

    __slots__ = ("_st",)

    def __init__(self) -> None:
        self._st = np.zeros(1, layout.state_dtype(_shared.SEA_STATE))
        self.reset()

    def reset(self) -> None:
        self._st[0] = layout.reset_values(_shared.SEA_STATE)

    @property
    def count(self) -> int:
        return int(self._st["n"][0])

    def update(self, h_cal_m: float, h_m: float, dt_s: float, p: SeaEstimatorParams
               ) -> SeaEstimate:
        """Take one radar/INS pair (both finite: the caller's rule); returns the estimate."""
        _shared.sea_update(self._st[0], float(h_cal_m), float(h_m), float(dt_s),
                           float(p.mean_tau_s), float(p.var_tau_s))
        return self.hold()

    def hold(self) -> SeaEstimate:
        """The last estimate (a frame without a radar sample)."""
        _, _, _, eta, mean, rate, hs = self._st[0].item()
        return SeaEstimate(eta, mean, rate, hs)
