"""The per-frame records of a flight: :data:`SIGNALS` (in-process) and the join of a
two-process flight's plant truth and autopilot debug records on their frame stamps
(:func:`merge_records`, :func:`merged_series`), so both give the same series."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from autopilot.vehicle import DEBUG_EXTRA_COLUMNS
from gcs_tools.flight.metrics import lyapunov
from seaskim.records import read_records

SIGNALS: tuple[str, ...] = (
    "t_s", "h_m", "h_d_m", "h_cal_m", "eta_m", "d_m_s2", "d_hat_m_s2", "ndo_gain",
    "thrust_n", "elevator_rad", "theta_rad", "theta_d_rad", "q_rad_s", "v_m_s", "alpha_rad",
    "gamma_rad", "e_h_m", "e_2u_m_s", "lyapunov", "x_m", "eta_radar_m", "load_factor",
    "envelope_mask",
) + DEBUG_EXTRA_COLUMNS
"""Per-frame records of a flight (SI units in the names). The last ones are the autopilot's
:data:`autopilot.vehicle.DEBUG_EXTRA_COLUMNS`: radar_valid (1/0), height_mode, the sea
estimator's eta_est_m / eta_mean_m / hs_est_m (NaN in follow mode) and every law's
``Debug.extra`` by name (NaN on frames of a law without that field)."""

Series = dict[str, NDArray[np.float64]]


def merged_series(out: Path) -> Series:
    """Join plant truth and autopilot debug records on their frame stamps (same SIGNALS
    names as the in-process runner)."""
    return merge_records(read_records(out / "plant_truth"), read_records(out / "autopilot_debug"))


def merge_records(truth: Series, dbg: Series) -> Series:
    """The join behind :func:`merged_series`, on rows in memory (also used on the rows read
    so far while a flight is still running, see gcs_tools.review).

    Rows are joined by frame stamp whatever their order in the files: only frames the plant
    flew count (its truth rows, each stamp once, in stamp order); a debug row for a stamp
    the plant never flew is ignored, and a stamp written twice counts once (its first row)."""
    truth, dbg = _flown(truth), _flown(dbg)
    n = len(truth["time_usec"])
    idx = np.searchsorted(dbg["time_usec"], truth["time_usec"])
    idx = np.clip(idx, 0, max(len(dbg["time_usec"]) - 1, 0))
    if n and len(dbg["time_usec"]):
        ok = dbg["time_usec"][idx] == truth["time_usec"]
    else:  # no autopilot rows (it died at once): every debug column is NaN
        ok = np.zeros(n, bool)

    def take(name: str) -> NDArray[np.float64]:
        v = np.full(n, np.nan)
        if n and len(dbg["time_usec"]) and name in dbg:  # (older records lack the extras)
            v[ok] = dbg[name][idx[ok]]
        return v

    d_hat = take("d_hat_m_s2")
    return {
        "t_s": truth["t_s"], "h_m": truth["h_m"], "h_d_m": take("h_d_m"),
        "h_cal_m": truth["h_cal_m"], "eta_m": truth["eta_m"], "d_m_s2": truth["d_m_s2"],
        "d_hat_m_s2": d_hat, "ndo_gain": take("ndo_gain"), "thrust_n": truth["thrust_n"],
        "elevator_rad": truth["elevator_rad"], "theta_rad": truth["theta_rad"],
        "theta_d_rad": take("theta_d_rad"), "q_rad_s": truth["q_rad_s"], "v_m_s": truth["v_m_s"],
        "alpha_rad": truth["alpha_rad"], "gamma_rad": truth["gamma_rad"],
        "e_h_m": take("e_h_m"), "e_2u_m_s": take("e_2u_m_s"),
        # the equation's one copy, run by numpy on arrays (compiled for them it would be a
        # second specialisation to compile, for no gain: issue 19)
        "lyapunov": lyapunov.py_func(take("lyap_ctrl"), truth["d_m_s2"], d_hat),
        "x_m": truth["x_m"],
        "eta_radar_m": truth["eta_radar_m"], "load_factor": truth["load_factor"],
        "envelope_mask": truth["envelope_mask"],
    } | {name: take(name) for name in DEBUG_EXTRA_COLUMNS}


def _flown(rows: Series) -> Series:
    """``rows`` with each finite stamp once (its first row in file order), sorted by stamp."""
    stamps = rows["time_usec"]
    finite = np.flatnonzero(np.isfinite(stamps))
    _, first = np.unique(stamps[finite], return_index=True)  # sorted stamps, first rows
    keep = finite[first]
    if len(keep) == len(stamps) and np.all(keep == np.arange(len(stamps))):
        return rows  # already clean (the usual case): no copy
    return {name: col[keep] for name, col in rows.items()}
