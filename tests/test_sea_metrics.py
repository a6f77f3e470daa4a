"""The realistic-sea metrics (realistic-sea-skimming section 6): on a hand-made series, and on
a flown realistic flight."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly
from gcs_tools.flight.metrics import SEA_METRIC_KEYS, flight_metrics, sea_metrics
from seaskim.outcomes import Outcome


def _series() -> dict[str, np.ndarray]:
    t = np.arange(0.0, 10.0, 0.5)  # 20 frames, hold from t = 4 s (frames 8..19)
    n = len(t)
    eta = np.where(t >= 4.0, np.tile([1.0, -1.0], n // 2), 7.0)
    h = np.full(n, 15.0)
    h[9], h[12] = 3.0, 4.5  # two frames below a 5 m H_MIN, one before the hold ignored:
    h[2] = 0.5
    mask = np.zeros(n)
    mask[[1, 5, 6]] = [4, 1, 32]
    load = np.full(n, 1.0)
    load[0] = 3.0
    elev = np.zeros(n)
    elev[10] = math.radians(1.0)  # a 1 deg blip: rate +-2 deg/s on two of 19 intervals
    thrust = np.linspace(0.0, 38.0, n)
    h_d = np.full(n, 15.0)
    h_cal = h_d + np.where(t >= 4.0, np.tile([0.3, -0.4], n // 2), 9.0)  # 9 m before the hold
    return {"t_s": t, "eta_m": eta, "h_m": h, "h_d_m": h_d, "h_cal_m": h_cal,
            "envelope_mask": mask, "load_factor": load, "elevator_rad": elev,
            "thrust_n": thrust}


def test_sea_metrics_on_a_hand_made_series() -> None:
    m = sea_metrics(_series(), hold_from_s=4.0, h_min_m=5.0)
    assert m["level_flight_rmse_m"] == pytest.approx(1.0)  # the 7 m before the hold is left out
    assert m["min_clearance_m"] == 3.0  # not the 0.5 m before the hold
    assert m["below_clearance_frac"] == pytest.approx(2 / 12)
    assert m["envelope_excursion_frac"] == pytest.approx(3 / 20)
    assert m["load_factor_rms"] == pytest.approx(math.sqrt((9.0 + 19.0) / 20.0))
    assert m["elevator_rate_rms_deg_s"] == pytest.approx(math.sqrt(2 * 4.0 / 19))
    assert m["mean_thrust_n"] == pytest.approx(19.0)
    assert m["mean_surface_rmse_m"] == pytest.approx(math.sqrt((0.09 + 0.16) / 2.0))
    assert tuple(m) == SEA_METRIC_KEYS


def test_flight_metrics_adds_them_only_with_a_hold_time() -> None:
    s = _series()
    assert "level_flight_rmse_m" not in flight_metrics(s, Outcome.COMPLETED)
    assert flight_metrics(s, Outcome.COMPLETED, hold_from_s=4.0)["min_clearance_m"] == 3.0


def test_realistic_flight_baseline_is_the_std_of_the_sea_along_the_path() -> None:
    """gcs fly's baseline: RMS of the true eta after the descent agrees with its std to 1 %
    (what holding h_cal = h_d would score), with the footprint radar on by default."""
    spec = FlightSpec(preset="realistic", encounter="head", sea_level=5, seed=0,
                      scenario=PaperScenario(duration_s=300.0))
    assert spec.beam_deg == 40.0
    result = fly(spec)
    m = result.metrics()
    assert set(SEA_METRIC_KEYS) <= set(m)
    hold = result.series["t_s"] >= spec.scenario.descent_end_s
    eta = result.series["eta_m"][hold]
    assert m["level_flight_rmse_m"] == pytest.approx(float(np.std(eta)), rel=0.01)
    assert 0.3 < m["level_flight_rmse_m"] < 1.5  # level 5: Hs 3.25 m, std ~ Hs / 4
    # the radar's footprint smooths the sea it sees: less variance than under the aircraft
    radar = result.series["eta_radar_m"][hold]
    assert np.std(radar) < np.std(eta)
