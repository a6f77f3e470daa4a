"""Flight envelope: angle of attack, airspeed and load-factor limits, and stall detection.

Table 2 has no stall, so the model flies on at any alpha. Realistic-sea flights must not:
alpha in [-4, 12] deg, V in [18, 34] m/s (18 m/s is level flight at alpha = 12 deg; above
~34 m/s trim alpha turns negative), load factor n = L / (m g) in [-1, 3]
(`realistic-sea-skimming.md` section 3). A frame outside any limit is an *excursion*;
alpha above its upper limit or V below its lower limit for longer than ``stall_hold_s`` is a
*stall*, which ends the flight with outcome ``envelope``.

Pure computation, compiled: :func:`excursion_mask` and :func:`stall_step` are the per-frame
rules, once (numba, callable from the plant's compiled core, sitl_plant/_core.py, which keeps
the timers in its state array); :class:`EnvelopeMonitor` is a thin Python holder of the same
timers for other callers. The per-frame masks are recorded with the ground truth and scored
after the flight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from numba import njit

# Bits of an excursion mask (one frame may set several).
ALPHA_LOW, ALPHA_HIGH, SPEED_LOW, SPEED_HIGH, LOAD_LOW, LOAD_HIGH = (1 << i for i in range(6))
STALL_BITS = ALPHA_HIGH | SPEED_LOW
"""The bits whose persistence is a stall."""


@njit(cache=True)
def excursion_mask(alpha_rad: float, v_m_s: float, load: float, alpha_min_rad: float,
                   alpha_max_rad: float, v_min_m_s: float, v_max_m_s: float, load_min: float,
                   load_max: float) -> int:
    """Excursion bits of one frame (0: inside the envelope); the limits as
    :class:`EnvelopeLimits` names them."""
    return ((ALPHA_LOW if alpha_rad < alpha_min_rad else 0)
            | (ALPHA_HIGH if alpha_rad > alpha_max_rad else 0)
            | (SPEED_LOW if v_m_s < v_min_m_s else 0)
            | (SPEED_HIGH if v_m_s > v_max_m_s else 0)
            | (LOAD_LOW if load < load_min else 0)
            | (LOAD_HIGH if load > load_max else 0))


@njit(cache=True)
def stall_step(mask: int, stall_frames: int, hold_frames: float) -> tuple[int, bool]:
    """The stall timer after a frame with excursion bits ``mask``: (consecutive frames with a
    stall bit set, whether they now exceed ``hold_frames = stall_hold_s / frame_dt_s``: a
    stall, which the caller latches)."""
    n = stall_frames + 1 if mask & STALL_BITS else 0
    return n, n > hold_frames


@dataclass(frozen=True)
class EnvelopeLimits:
    """Envelope of the paper's airframe (SI; angles in rad)."""

    alpha_min_rad: float = math.radians(-4.0)
    alpha_max_rad: float = math.radians(12.0)
    v_min_m_s: float = 18.0
    v_max_m_s: float = 34.0
    load_min: float = -1.0
    load_max: float = 3.0
    stall_hold_s: float = 0.5

    def __post_init__(self) -> None:
        for f in fields(self):
            if not math.isfinite(getattr(self, f.name)):
                raise ValueError(f"EnvelopeLimits.{f.name} must be finite")
        for lo, hi in (("alpha_min_rad", "alpha_max_rad"), ("v_min_m_s", "v_max_m_s"),
                       ("load_min", "load_max")):
            if not getattr(self, lo) < getattr(self, hi):
                raise ValueError(f"EnvelopeLimits.{lo} must be < {hi}")
        if self.stall_hold_s < 0.0:
            raise ValueError("EnvelopeLimits.stall_hold_s must be >= 0")

    def mask(self, alpha_rad: float, v_m_s: float, load: float) -> int:
        """Excursion bits of one frame (0: inside the envelope): :func:`excursion_mask`."""
        return int(excursion_mask(float(alpha_rad), float(v_m_s), float(load),
                                  self.alpha_min_rad, self.alpha_max_rad, self.v_min_m_s,
                                  self.v_max_m_s, self.load_min, self.load_max))


class EnvelopeMonitor:
    """Frame-by-frame excursions and stall timer (the stall bits: ALPHA_HIGH | SPEED_LOW).

    The plant does not use it: its compiled core calls :func:`excursion_mask` and
    :func:`stall_step` on its own state array (the same rules)."""

    def __init__(self, limits: EnvelopeLimits, frame_dt_s: float) -> None:
        self.limits = limits
        self._hold_frames = limits.stall_hold_s / frame_dt_s
        self.reset()

    def reset(self) -> None:
        self.stall_frames = 0  # consecutive frames with a stall bit set
        self.excursion_frames = 0
        self.stalled = False

    def step(self, alpha_rad: float, v_m_s: float, load: float) -> int:
        """Record one frame; returns its excursion mask. Sets ``stalled`` once the stall bits
        have held for longer than ``stall_hold_s``."""
        m = self.limits.mask(alpha_rad, v_m_s, load)
        if m:
            self.excursion_frames += 1
        n, stall = stall_step(m, self.stall_frames, self._hold_frames)
        self.stall_frames = int(n)
        self.stalled = self.stalled or bool(stall)
        return m

