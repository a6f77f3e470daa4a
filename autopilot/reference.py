"""Height reference h_d(t) with continuous first and second derivatives (spec section 5).

A reference is a list of quintic segments; between and after segments it holds its value.
Each segment joins position, velocity and acceleration of what came before, so a new
target commanded mid-manoeuvre (``retarget``) keeps h_d, hdot_d and hddot_d continuous.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray


class RefPoint(NamedTuple):
    """Reference height (m), rate (m/s), acceleration (m/s^2)."""

    h_m: float
    hdot_m_s: float
    hddot_m_s2: float


@dataclass(frozen=True)
class Quintic:
    """h(t0 + tau) = sum c_i tau^i on tau in [0, duration_s]."""

    t0_s: float
    duration_s: float
    c: tuple[float, float, float, float, float, float]
    h1_m: float = math.nan  # the exact end height (the polynomial gives it to ~1e-14 m)

    @staticmethod
    def joining(t0_s: float, duration_s: float, start: RefPoint, h1_m: float) -> Quintic:
        """The quintic from ``start`` (h, hdot, hddot) to rest at ``h1_m`` in ``duration_s``."""
        if not duration_s > 0.0:
            raise ValueError(f"duration_s must be > 0, got {duration_s!r}")
        h0, v0, a0 = start
        T = duration_s
        dh = h1_m - h0 - v0 * T - 0.5 * a0 * T * T
        dv = -v0 - a0 * T
        da = -a0
        c3 = (10 * dh - 4 * dv * T + 0.5 * da * T * T) / T**3
        c4 = (-15 * dh + 7 * dv * T - da * T * T) / T**4
        c5 = (6 * dh - 3 * dv * T + 0.5 * da * T * T) / T**5
        return Quintic(t0_s, T, (h0, v0, 0.5 * a0, c3, c4, c5), h1_m)

    def at(self, t_s: float) -> RefPoint:
        return RefPoint(*quintic_at(self.row(), t_s))

    def row(self) -> NDArray[np.float64]:
        """The segment as a row of :data:`SEGMENT_COLUMNS` (what the compiled code reads)."""
        return np.array((self.t0_s, self.duration_s, *self.c, self.h1_m))


SEGMENT_COLUMNS = ("t0_s", "duration_s", "c0", "c1", "c2", "c3", "c4", "c5", "h1_m")
"""A quintic segment as a float64 row (the compiled reference reads these)."""


@njit(cache=True)
def quintic_at(seg: NDArray[np.float64], t_s: float) -> tuple[float, float, float]:
    """One segment (a row of :data:`SEGMENT_COLUMNS`) at ``t_s``: (h, hdot, hddot), the only
    copy of the polynomial. Before its start it gives its start; at and after its end the
    exact end height at rest."""
    t0, duration = seg[0], seg[1]
    tau = t_s - t0
    if 0.0 > tau:  # min(max(tau, 0), duration) as Python's min/max (NaN stays NaN)
        tau = 0.0
    if duration < tau:
        tau = duration
    c0, c1, c2, c3, c4, c5 = seg[2], seg[3], seg[4], seg[5], seg[6], seg[7]
    h = c0 + tau * (c1 + tau * (c2 + tau * (c3 + tau * (c4 + tau * c5))))
    if t_s - t0 >= duration:
        h1 = seg[8]
        return (h1 if math.isfinite(h1) else h), 0.0, 0.0
    v = c1 + tau * (2 * c2 + tau * (3 * c3 + tau * (4 * c4 + tau * 5 * c5)))
    a = 2 * c2 + tau * (6 * c3 + tau * (12 * c4 + tau * 20 * c5))
    return h, v, a


@njit(cache=True)
def reference_at(table: NDArray[np.float64], initial_h_m: float, t_s: float
                 ) -> tuple[float, float, float]:
    """A piecewise-quintic reference (rows of :data:`SEGMENT_COLUMNS` in time order) at
    ``t_s``: the last segment started at or before ``t_s``, else the initial height."""
    for i in range(table.shape[0] - 1, -1, -1):
        if t_s >= table[i, 0]:
            return quintic_at(table[i], t_s)
    return initial_h_m, 0.0, 0.0


class HeightReference:
    """Piecewise-quintic height reference (see module doc)."""

    def __init__(self, initial_h_m: float) -> None:
        if not math.isfinite(initial_h_m):
            raise ValueError(f"initial_h_m must be finite, got {initial_h_m!r}")
        self._initial = float(initial_h_m)
        self._set_segments([])

    @property
    def target_h_m(self) -> float:
        """Where the reference comes to rest."""
        return self._segments[-1].h1_m if self._segments else self._initial

    def at(self, t_s: float) -> RefPoint:
        return RefPoint(*reference_at(self._table, self._initial, t_s))

    def table(self) -> tuple[NDArray[np.float64], float]:
        """The segments as rows of :data:`SEGMENT_COLUMNS` and the initial height (for
        :func:`reference_at` in compiled code)."""
        return self._table, self._initial

    def _set_segments(self, segments: list[Quintic]) -> None:
        self._segments = segments
        self._table = np.array([seg.row() for seg in segments]).reshape(-1, len(SEGMENT_COLUMNS))

    def add_move(self, t0_s: float, h1_m: float, duration_s: float) -> None:
        """Append a move starting at ``t0_s`` (at or after the last segment's start)."""
        if self._segments and t0_s < self._segments[-1].t0_s:
            raise ValueError("moves must be added in time order")
        if not math.isfinite(h1_m):
            raise ValueError(f"target height must be finite, got {h1_m!r}")
        self._set_segments([*self._segments,
                            Quintic.joining(t0_s, duration_s, self.at(t0_s), h1_m)])

    def retarget(self, t_s: float, h1_m: float, mean_rate_m_s: float,
                 min_duration_s: float = 2.0) -> float:
        """Replace any future plan with a move to ``h1_m`` from ``t_s``; returns its duration.

        The duration is |dh| / mean_rate (at least ``min_duration_s``). Commanding the current
        target again changes nothing (retries are harmless).
        """
        if not (math.isfinite(h1_m) and mean_rate_m_s > 0.0):
            raise ValueError("need a finite target and a positive rate")
        # The quintic evaluated at its end is the target only to rounding (~1e-14 m).
        same = abs(self.target_h_m - h1_m) <= 1e-9 * max(1.0, abs(h1_m))
        if self._segments and same and self._segments[-1].t0_s <= t_s:
            return self._segments[-1].duration_s
        # moves starting now or later are replaced; of the past, two suffice for at()
        self._set_segments([s for s in self._segments if s.t0_s < t_s][-2:])
        start = self.at(t_s)
        duration = max(abs(h1_m - start.h_m) / mean_rate_m_s, min_duration_s)
        self._set_segments([*self._segments, Quintic.joining(t_s, duration, start, h1_m)])
        return duration


@dataclass(frozen=True)
class PaperScenario:
    """Spec section 5: start at 50 m, cruise, quintic descent to 15 m, hold; 708 s."""

    initial_h_m: float = 50.0
    final_h_m: float = 15.0
    cruise_s: float = 40.0
    descent_s: float = 80.0
    duration_s: float = 708.0

    def __post_init__(self) -> None:
        for name in ("initial_h_m", "final_h_m", "descent_s", "duration_s"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0.0:
                raise ValueError(f"PaperScenario.{name} must be finite and > 0, got {v!r}")
        if not math.isfinite(self.cruise_s) or self.cruise_s < 0.0:
            raise ValueError(f"PaperScenario.cruise_s must be >= 0, got {self.cruise_s!r}")

    @property
    def descent_end_s(self) -> float:
        """When the descent ends and the hold at ``final_h_m`` begins (s)."""
        return self.cruise_s + self.descent_s

    def reference(self) -> HeightReference:
        ref = HeightReference(self.initial_h_m)
        ref.add_move(self.cruise_s, self.final_h_m, self.descent_s)
        return ref
