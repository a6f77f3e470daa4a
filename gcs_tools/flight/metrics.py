"""A flight's numbers (Tables 5-7, spec section 5; realistic-sea-skimming section 6) and the
two per-frame truths the in-process and two-process flights share: the Eq. 22 Lyapunov
function and the outcome.

Plain functions of arrays; no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Generator, Iterator
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from seaskim.airframe import AirframeParams
from seaskim.outcomes import Outcome

BAND_FRACTION = 0.03
"""Table 5's accuracy band: |h - h_d| <= 3 % of h_d."""

H_MIN_DEFAULT_M = 5.0
"""``below_clearance_frac``'s height when no H_MIN is given (the parameter's default)."""

SEA_METRIC_KEYS = ("level_flight_rmse_m", "min_clearance_m", "below_clearance_frac",
                   "envelope_excursion_frac", "load_factor_rms", "elevator_rate_rms_deg_s",
                   "mean_thrust_n", "mean_surface_rmse_m")
"""The section-6 metrics, in the order summaries and rows list them."""

_AIRFRAME = AirframeParams()



@njit(cache=True)
def lyapunov(lyap_ctrl: Any, d_m_s2: Any, d_hat_m_s2: Any) -> Any:  # floats or float arrays
    """Eq. 22: the controller's part (e_h, e_2u; ``Debug.lyap_ctrl``) plus d_tilde^2 / 2,
    with d_tilde = d - d_hat from the plant's truth (compiled: the in-process runner's loop
    calls it per frame, the two-process join on arrays)."""
    d_tilde = d_m_s2 - d_hat_m_s2
    return lyap_ctrl + 0.5 * d_tilde * d_tilde


def measured_hs_m(eta_m: NDArray[np.float64]) -> float:
    """Significant height of the wave record seen in flight, 4 std(eta) (m; spec section 2)."""
    return float(4.0 * np.std(eta_m)) if len(eta_m) else math.nan


PAIRWISE_BLOCK = 128
"""numpy's pairwise summation: a run of at most this many values is summed with eight running
sums; a longer one is halved (to a multiple of 8) and its halves' sums added."""


def _pairwise_blocks(n: int) -> Iterator[int]:
    """The lengths of the runs numpy's pairwise summation of ``n`` values sums directly, in
    order (numpy/_core/src/umath/loops_utils.h.src, ``pairwise_sum``)."""
    if n <= PAIRWISE_BLOCK:
        yield n
        return
    n2 = n // 2
    n2 -= n2 % 8
    yield from _pairwise_blocks(n2)
    yield from _pairwise_blocks(n - n2)


def _pairwise_tree(n: int) -> Generator[None, float, float]:
    """Receives the runs' sums in order (``send``) and returns their sum added as numpy adds
    them: the left half's plus the right half's, down the same halving."""
    if n <= PAIRWISE_BLOCK:
        return (yield)
    n2 = n // 2
    n2 -= n2 % 8
    left = yield from _pairwise_tree(n2)
    right = yield from _pairwise_tree(n - n2)
    return left + right


def _run_sums(x: NDArray[np.float64], lengths: list[int]) -> NDArray[np.float64]:
    """The sums of consecutive runs of ``x`` (of ``lengths``), each added as numpy adds a run:
    under 8 values one by one from 0.0; else eight running sums r[j] over x[j::8], joined as
    ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7)), then the rest one by one. Runs of one
    length go together, each operation one numpy element-wise step (IEEE, so bit for bit)."""
    runs = np.asarray(lengths)
    starts = np.concatenate(([0], np.cumsum(runs)[:-1]))
    out = np.empty(len(runs))
    for m in np.unique(runs):
        which = np.flatnonzero(runs == m)
        block = x[starts[which][:, None] + np.arange(m)]
        if m < 8:
            res = np.zeros(len(which))
            for i in range(m):
                res = res + block[:, i]
        else:
            r = block[:, :8].copy()
            whole = m - m % 8
            for i in range(8, whole, 8):
                r += block[:, i:i + 8]
            res = ((r[:, 0] + r[:, 1]) + (r[:, 2] + r[:, 3])) + \
                ((r[:, 4] + r[:, 5]) + (r[:, 6] + r[:, 7]))
            for i in range(whole, m):
                res = res + block[:, i]
        out[which] = res
    return out


class PairwiseSum:
    """``np.add.reduce`` of ``n`` float64 values given in pieces (:meth:`add`, in order), to the
    last bit: numpy's pairwise summation walked in order, holding one run (< 128 values) and
    the tree's pending half sums (~log2 n). Given all ``n`` at once it is ``np.add.reduce``
    itself. So a mean or an RMS over records read block by block is the one numpy gives on the
    whole column in memory."""

    def __init__(self, n: int) -> None:
        self.n, self.seen = n, 0
        self.total: float = 0.0 if n == 0 else math.nan  # the empty sum is 0.0, as numpy's
        self._blocks = _pairwise_blocks(n)
        self._next = next(self._blocks) if n else 0
        self._tree = _pairwise_tree(n)
        if n:
            next(self._tree)
        self._held = np.zeros(0)

    def add(self, x: NDArray[np.float64]) -> None:
        """The next values, in order."""
        if self.seen + len(x) > self.n:
            raise ValueError(f"more than the {self.n} values announced")
        if self.seen == 0 and len(x) == self.n:  # all of them at once
            self.seen = self.n
            self.total = float(np.add.reduce(x)) if self.n else 0.0
            return
        self.seen += len(x)
        buf = np.concatenate((self._held, x)) if len(self._held) else x
        lengths, used = [], 0
        while self._next and used + self._next <= len(buf):
            lengths.append(self._next)
            used += self._next
            self._next = next(self._blocks, 0)
        if lengths:
            for run_sum in _run_sums(buf, lengths):
                try:
                    self._tree.send(float(run_sum))
                except StopIteration as done:
                    self.total = float(done.value)
        self._held = np.array(buf[used:])


def _count(mask: NDArray[np.bool_]) -> int:
    return int(np.count_nonzero(mask))


class FlightMetrics:
    """:func:`flight_metrics` over a series given in blocks of rows, in two passes: first every
    block's ``t_s`` to :meth:`count` (how many values each mean will have), then every block to
    :meth:`add`, then :meth:`result`. Holds a few numbers and one run per sum
    (:class:`PairwiseSum`): the metrics of records on disk in bounded memory, equal to the
    float to those of the whole series in memory (a series given as one block is the same
    numpy call as before)."""

    def __init__(self, outcome: Outcome, skip_s: float = 0.0,
                 airframe: AirframeParams = _AIRFRAME, hold_from_s: float | None = None,
                 h_min_m: float = H_MIN_DEFAULT_M) -> None:
        self.outcome, self.skip_s, self.airframe = outcome, skip_s, airframe
        self.hold_from_s, self.h_min_m = hold_from_s, h_min_m
        self.n = self.n_sel = self.n_hold = 0
        self._started = False

    def count(self, t_s: NDArray[np.float64]) -> None:
        """First pass: the next block's times."""
        self.n += len(t_s)
        self.n_sel += _count(t_s >= self.skip_s)
        if self.hold_from_s is not None:
            self.n_hold += _count(t_s >= self.hold_from_s)

    def _start(self) -> None:
        self._started = True
        self.err2 = PairwiseSum(self.n_sel)
        self.in_band = self.at_limit = self.elev_at_limit = 0
        self.all_finite = True
        self.max_abs_err: float | None = None
        self.t_last = 0.0
        if self.hold_from_s is not None:
            self.eta2, self.surface2 = PairwiseSum(self.n_hold), PairwiseSum(self.n_hold)
            self.load2, self.thrust = PairwiseSum(self.n), PairwiseSum(self.n)
            self.rate2 = PairwiseSum(max(self.n - 1, 0))
            self.below = self.outside = 0
            self.min_h_hold: float | None = None
            self._last: tuple[float, float] | None = None  # the last row's (t, elevator)

    def add(self, s: dict[str, NDArray[np.float64]]) -> None:
        """Second pass: the next block of rows (the SIGNALS ``flight_metrics`` reads)."""
        if not self._started:
            self._start()
        t = s["t_s"]
        if not len(t):
            return
        a = self.airframe
        sel = t >= self.skip_s
        err = s["h_m"][sel] - s["h_d_m"][sel]
        band = BAND_FRACTION * np.abs(s["h_d_m"][sel])
        thrust = s["thrust_n"][sel]
        elev = np.abs(s["elevator_rad"][sel])
        finite = np.isfinite(err)
        self.in_band += _count(finite & (np.abs(err) <= band))
        self.all_finite = self.all_finite and bool(finite.all())
        self.err2.add(err**2)
        if len(err):  # max and min are exact in any order (NaN wins, as in np.max)
            m = np.max(np.abs(err))
            self.max_abs_err = m if self.max_abs_err is None else np.maximum(self.max_abs_err, m)
        self.at_limit += _count((thrust >= a.thrust_max_n - 1e-6)
                                | (thrust <= a.thrust_min_n + 1e-6))
        self.elev_at_limit += _count(elev >= a.elevator_max_rad - 1e-9)
        self.t_last = float(t[-1])
        if self.hold_from_s is None:
            return
        hold = t >= self.hold_from_s
        eta = s["eta_m"][hold]
        self.eta2.add(eta * eta)
        h_hold = s["h_m"][hold]
        if len(h_hold):
            m = np.min(h_hold)
            self.min_h_hold = m if self.min_h_hold is None else np.minimum(self.min_h_hold, m)
        self.below += _count(h_hold < self.h_min_m)
        surface = s["h_cal_m"][hold] - s["h_d_m"][hold]
        self.surface2.add(surface * surface)
        self.outside += _count(s["envelope_mask"] != 0)
        lf = s["load_factor"]
        self.load2.add(lf * lf)
        e = s["elevator_rad"]
        if self._last is None:  # the first block: its own differences
            rate = np.diff(e) / np.diff(t)
        else:  # and from the previous block's last row on
            rate = np.diff(np.concatenate(([self._last[1]], e))) / np.diff(
                np.concatenate(([self._last[0]], t)))
        self.rate2.add(rate * rate)
        self._last = (float(t[-1]), float(e[-1]))
        self.thrust.add(s["thrust_n"])

    def result(self) -> dict[str, Any]:
        """The metrics (the same keys and values as :func:`flight_metrics`)."""
        if not self._started:
            self._start()
        n, n_sel, n_hold = self.n, self.n_sel, self.n_hold
        sums = [self.err2] + ([] if self.hold_from_s is None else [
            self.eta2, self.surface2, self.load2, self.thrust, self.rate2])
        if any(ps.seen != ps.n for ps in sums):
            raise ValueError("count() and add() were not given the same rows")
        sea: dict[str, float] = {} if self.hold_from_s is None else {
            "level_flight_rmse_m": _rms(self.eta2),
            "min_clearance_m": float(self.min_h_hold) if self.min_h_hold is not None
            else math.nan,
            "below_clearance_frac": self.below / n_hold if n_hold else math.nan,
            "envelope_excursion_frac": self.outside / n if n else math.nan,
            "load_factor_rms": _rms(self.load2),
            "elevator_rate_rms_deg_s": math.degrees(_rms(self.rate2)) if n > 1 else math.nan,
            "mean_thrust_n": float(np.float64(self.thrust.total) / n) if n else math.nan,
            "mean_surface_rmse_m": _rms(self.surface2),
        }
        if n == 0:
            return {"accuracy": 0.0, "rmse_m": math.inf, "max_error_m": math.inf,
                    "thrust_saturated_frac": 0.0, "elevator_saturated_frac": 0.0,
                    "sim_time_s": 0.0, "diverged": True, "outcome": self.outcome} | sea
        if self.all_finite and self.max_abs_err is None:  # as np.max of nothing
            raise ValueError("zero-size array to reduction operation maximum which has no "
                             "identity")
        return {
            "accuracy": self.in_band / max(n_sel, 1),
            "rmse_m": float(np.sqrt(np.float64(self.err2.total) / n_sel)) if self.all_finite
            else math.inf,
            "max_error_m": float(self.max_abs_err) if self.all_finite  # type: ignore[arg-type]
            else math.inf,
            "thrust_saturated_frac": self.at_limit / n_sel if n_sel else math.nan,
            "elevator_saturated_frac": self.elev_at_limit / n_sel if n_sel else math.nan,
            "sim_time_s": self.t_last,
            "diverged": self.outcome != Outcome.COMPLETED,
            "outcome": self.outcome,
        } | sea


def _rms(ps: PairwiseSum) -> float:
    """sqrt(mean(x * x)) from the sum of the squares; NaN without values."""
    return float(np.sqrt(np.float64(ps.total) / ps.n)) if ps.n else math.nan


def sea_metrics(series: dict[str, NDArray[np.float64]], hold_from_s: float,
                h_min_m: float = H_MIN_DEFAULT_M) -> dict[str, float]:
    """What doing nothing would have scored, the clearance, the envelope and the control
    activity of one flight (realistic-sea-skimming section 6; SI, fractions in [0, 1]).

    - ``level_flight_rmse_m``: RMS of the true surface eta along the flown path for
      ``t >= hold_from_s`` (the hold after the descent): the RMSE of flying level at
      ``h_cal = h_d``, the baseline every controller must beat to help.
    - ``min_clearance_m``, ``below_clearance_frac``: the lowest true height above the local
      surface and the fraction of frames below ``h_min_m``, both for ``t >= hold_from_s``.
    - ``envelope_excursion_frac``: frames outside the envelope (any limit), whole flight.
    - ``load_factor_rms``: RMS of n = L / (m g), whole flight (1.0 in level flight).
    - ``elevator_rate_rms_deg_s``: RMS rate of the applied elevator (deg/s).
    - ``mean_thrust_n``: mean applied thrust (N).
    - ``mean_surface_rmse_m``: RMS of ``h_cal - h_d`` for ``t >= hold_from_s``: the error of
      the height above the mean sea surface (the waves' mean is 0), what height modes mean
      and clearance hold (``rmse_m`` is the error above the local surface, the follow
      mode's objective; in clearance mode this is against h_d, not a raised floor).
    """
    m = flight_metrics(series, Outcome.COMPLETED, hold_from_s=hold_from_s, h_min_m=h_min_m)
    return {k: m[k] for k in SEA_METRIC_KEYS}


def flight_metrics(series: dict[str, NDArray[np.float64]], outcome: Outcome,
                   skip_s: float = 0.0, airframe: AirframeParams = _AIRFRAME,
                   hold_from_s: float | None = None,
                   h_min_m: float = H_MIN_DEFAULT_M) -> dict[str, Any]:
    """accuracy (fraction in the 3 % band), RMSE and max |h - h_d|, and the fractions of time
    at a thrust limit (``airframe.thrust_min_n``/``thrust_max_n``) and at the elevator's
    +-``elevator_max_rad``; with ``hold_from_s`` (the end of the descent) also
    :func:`sea_metrics`. The whole series as one block of :class:`FlightMetrics` (records on
    disk go block by block: :func:`gcs_tools.flight.records.record_metrics`)."""
    acc = FlightMetrics(outcome, skip_s, airframe, hold_from_s, h_min_m)
    acc.count(series["t_s"])
    acc.add(series)
    return acc.result()
