"""Radar altimeter options: height above the local sea surface (spec section 3, paper Eq. 8).

The reading itself (Eq. 8 and these errors, latency included) is per-frame maths, compiled
once in sitl_plant/_core.py (``radar_reading``, ``plant_measure``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields


@dataclass(frozen=True)
class AltimeterParams:
    """Radar options; all off by default (an ideal sensor, as in the paper)."""

    noise_std_m: float = 0.0
    rate_noise_std_m_s: float = 0.0
    bias_m: float = 0.0
    dropout_prob: float = 0.0
    max_range_m: float = 500.0
    beam_rad: float = 0.0
    """Full beamwidth; 0 = a point radar (the paper), > 0 averages the sea over the footprint
    (sitl_plant/footprint.py)."""
    latency_s: float = 0.0
    """Age of each reading when it is reported (whole frames; 0 = none)."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not math.isfinite(value):
                raise ValueError(f"AltimeterParams.{f.name} must be finite, got {value!r}")
        for name in ("noise_std_m", "rate_noise_std_m_s"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"AltimeterParams.{name} must be >= 0, got {getattr(self, name)}")
        if not 0.0 <= self.dropout_prob < 1.0:
            raise ValueError(f"AltimeterParams.dropout_prob must be in [0, 1), got "
                             f"{self.dropout_prob}")
        if self.max_range_m <= 0.0:
            raise ValueError(f"AltimeterParams.max_range_m must be > 0, got {self.max_range_m}")
        if not 0.0 <= self.beam_rad < math.radians(120.0):
            raise ValueError(f"AltimeterParams.beam_rad must be in [0, 120 deg), got "
                             f"{math.degrees(self.beam_rad):g} deg")
        if not 0.0 <= self.latency_s <= 1.0:
            raise ValueError(f"AltimeterParams.latency_s must be in [0, 1] s, got "
                             f"{self.latency_s}")

    @property
    def ideal(self) -> bool:
        return (self.noise_std_m == 0.0 and self.rate_noise_std_m_s == 0.0
                and self.bias_m == 0.0 and self.dropout_prob == 0.0)
