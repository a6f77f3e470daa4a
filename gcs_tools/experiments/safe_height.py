"""The lowest safe hold height (issue 22 item 3): on a grid of hold heights, the lowest at
which no flight of N (N >= 59: 95 % confidence that at least 95 % of flights keep the margin,
Hanson and Beard, NASA/TP-2010-216447; with no failure in N runs the failure probability is
below 3/N at 95 %) comes closer than a margin (1 m) to the local surface, or ends otherwise
than completed.

The search: the flights' worst clearance falls as the hold height falls (the waves do not
depend on it), so the lowest safe grid height is found by bisection between a height known to
fail and one known to pass; a height fails at its first bad flight (the seeds flown in order,
``jobs`` at a time), so only passing heights cost all N flights. Plain computation over
``gcs_tools.flight.fly``; no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any

from autopilot.params import HEIGHT_MODES
from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly

CLEARANCE_MODE = HEIGHT_MODES.index("clearance")
RELIABILITY_FLIGHTS = 59
"""The fewest flights with no failure that show 95 % reliability at 95 % confidence."""


@dataclass(frozen=True)
class HeightTrial:
    """The flights at one hold height: did every one keep the margin, and the worst one."""

    height_m: float
    passed: bool
    flights: int
    worst_seed: int
    worst_clearance_m: float
    worst_outcome: str


@dataclass
class SafeHeight:
    """The search's result: the lowest passing grid height (None: none up to ``top``) and
    every height tried."""

    lowest_m: float | None
    trials: list[HeightTrial] = field(default_factory=list)

    @property
    def setting(self) -> HeightTrial | None:
        """The failing trial just below the lowest safe height (the flight that sets it)."""
        if self.lowest_m is None:
            return None
        below = [t for t in self.trials if not t.passed and t.height_m < self.lowest_m]
        return max(below, key=lambda t: t.height_m) if below else None


def flight_clearance(spec: FlightSpec) -> tuple[float, str]:
    """(min clearance over the hold, outcome) of one flight; a flight that did not complete
    counts as -inf."""
    m = fly(spec).metrics()
    clearance = m["min_clearance_m"]
    if m["outcome"] != "completed" or not math.isfinite(clearance):
        return -math.inf, str(m["outcome"])
    return float(clearance), str(m["outcome"])


def with_height(base: FlightSpec, height_m: float, seed: int) -> FlightSpec:
    """``base`` holding ``height_m``: the scenario's final height, and in clearance mode (whose
    floor is H_MIN + HGT_CLR_K Hs_est) H_MIN too (h_cmd = H_MIN)."""
    sc = base.scenario
    params = dict(base.params)
    if int(params.get("HGT_MODE", 0.0)) == CLEARANCE_MODE:
        params["H_MIN"] = height_m
    return base.with_(seed=seed, params=tuple(params.items()), scenario=PaperScenario(
        initial_h_m=max(sc.initial_h_m, height_m), final_h_m=height_m, cruise_s=sc.cruise_s,
        descent_s=sc.descent_s, duration_s=sc.duration_s))


def trial(base: FlightSpec, height_m: float, seeds: list[int], margin_m: float,
          pool: Executor | None, jobs: int = 1) -> HeightTrial:
    """The flights of ``seeds`` at ``height_m``, stopping at the first one closer than the
    margin (or not completed)."""
    worst = (math.inf, -1, "completed")
    flown = 0
    for chunk in _chunks(seeds, max(1, jobs)):
        specs = [with_height(base, height_m, s) for s in chunk]
        results = (pool.map(flight_clearance, specs) if pool is not None
                   else map(flight_clearance, specs))
        for seed, (clearance, outcome) in zip(chunk, results, strict=True):
            flown += 1
            if clearance < worst[0]:
                worst = (clearance, seed, outcome)
        if worst[0] < margin_m:
            return HeightTrial(height_m, False, flown, worst[1], worst[0], worst[2])
    return HeightTrial(height_m, True, flown, worst[1], worst[0], worst[2])


def lowest_safe_height(base: FlightSpec, seeds: list[int], low_m: float = 1.0,
                       top_m: float = 40.0, step_m: float = 0.5, margin_m: float = 1.0,
                       pool: Executor | None = None, jobs: int = 1,
                       progress: Callable[[HeightTrial], Any] | None = None,
                       hint_m: float | None = None) -> SafeHeight:
    """Bisection on the grid ``low_m, low_m + step_m, ... <= top_m`` (see module doc).

    ``hint_m``, a previous answer (the same cell before a change of the law): its grid height
    is flown first, then the one below if it passed, the one above if not. If they bracket
    the answer (one passes, the step below it fails) that is it, for two trials instead of
    the ~6 of a bisection; otherwise the bisection goes on from the bounds they set. Either
    way the answer is the bisection's, the flights' worst clearance falling with the hold
    height."""
    grid = [low_m + i * step_m for i in range(int(round((top_m - low_m) / step_m)) + 1)]
    result = SafeHeight(None)

    lo: int = -1  # the highest grid index known to fail (-1: below the grid)
    hi: int | None = None  # the lowest known to pass

    def probe(i: int) -> None:
        nonlocal lo, hi
        t = trial(base, grid[i], seeds, margin_m, pool, jobs)
        result.trials.append(t)
        if progress is not None:
            progress(t)
        if t.passed:
            hi = i
        else:
            lo = i

    top = len(grid) - 1
    if hint_m is not None:
        k = min(range(len(grid)), key=lambda i: abs(grid[i] - hint_m))
        probe(k)
        neighbour = k - 1 if hi == k else k + 1
        if 0 <= neighbour <= top:
            probe(neighbour)
    if hi is None and lo < top:
        probe(top)
    if hi is None:
        return result
    while hi - lo > 1:
        probe((lo + hi) // 2)
    result.lowest_m = grid[hi]
    return result


def _chunks(items: list[int], n: int) -> Iterator[list[int]]:
    for i in range(0, len(items), n):
        yield items[i:i + n]
