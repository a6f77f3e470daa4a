"""A flight's numbers (Tables 5-7, spec section 5; realistic-sea-skimming section 6) and the
two per-frame truths the in-process and two-process flights share: the Eq. 22 Lyapunov
function and the outcome.

Plain functions of arrays; no I/O.
"""

from __future__ import annotations

import math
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


def _rms(x: NDArray[np.float64]) -> float:
    return float(np.sqrt(np.mean(x * x))) if len(x) else math.nan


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
    t = series["t_s"]
    hold = t >= hold_from_s
    h_hold = series["h_m"][hold]
    rate = np.diff(series["elevator_rad"]) / np.diff(t) if len(t) > 1 else np.zeros(0)
    some = len(t) > 0
    return {
        "level_flight_rmse_m": _rms(series["eta_m"][hold]),
        "min_clearance_m": float(np.min(h_hold)) if len(h_hold) else math.nan,
        "below_clearance_frac": float(np.mean(h_hold < h_min_m)) if len(h_hold) else math.nan,
        "envelope_excursion_frac": float(np.mean(series["envelope_mask"] != 0)) if some
        else math.nan,
        "load_factor_rms": _rms(series["load_factor"]),
        "elevator_rate_rms_deg_s": math.degrees(_rms(rate)) if len(rate) else math.nan,
        "mean_thrust_n": float(np.mean(series["thrust_n"])) if some else math.nan,
        "mean_surface_rmse_m": _rms(series["h_cal_m"][hold] - series["h_d_m"][hold]),
    }


def flight_metrics(series: dict[str, NDArray[np.float64]], outcome: Outcome,
                   skip_s: float = 0.0, airframe: AirframeParams = _AIRFRAME,
                   hold_from_s: float | None = None,
                   h_min_m: float = H_MIN_DEFAULT_M) -> dict[str, Any]:
    """accuracy (fraction in the 3 % band), RMSE and max |h - h_d|, and the fractions of time
    at a thrust limit (``airframe.thrust_min_n``/``thrust_max_n``) and at the elevator's
    +-``elevator_max_rad``; with ``hold_from_s`` (the end of the descent) also
    :func:`sea_metrics`."""
    sea = {} if hold_from_s is None else sea_metrics(series, hold_from_s, h_min_m)
    if len(series["t_s"]) == 0:
        return {"accuracy": 0.0, "rmse_m": math.inf, "max_error_m": math.inf,
                "thrust_saturated_frac": 0.0, "elevator_saturated_frac": 0.0, "sim_time_s": 0.0,
                "diverged": True, "outcome": outcome} | sea
    sel = series["t_s"] >= skip_s
    err = series["h_m"][sel] - series["h_d_m"][sel]
    band = BAND_FRACTION * np.abs(series["h_d_m"][sel])
    thrust = series["thrust_n"][sel]
    elev = np.abs(series["elevator_rad"][sel])
    n = max(int(sel.sum()), 1)
    finite = np.isfinite(err)
    at_limit = ((thrust >= airframe.thrust_max_n - 1e-6)
                | (thrust <= airframe.thrust_min_n + 1e-6))
    return {
        "accuracy": float(np.sum(finite & (np.abs(err) <= band)) / n),
        "rmse_m": float(np.sqrt(np.mean(err**2))) if finite.all() else math.inf,
        "max_error_m": float(np.max(np.abs(err))) if finite.all() else math.inf,
        "thrust_saturated_frac": float(np.mean(at_limit)),
        "elevator_saturated_frac": float(np.mean(elev >= airframe.elevator_max_rad - 1e-9)),
        "sim_time_s": float(series["t_s"][-1]) if len(series["t_s"]) else 0.0,
        "diverged": outcome != Outcome.COMPLETED,
        "outcome": outcome,
    } | sea
